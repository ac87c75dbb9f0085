%YAML:1.0
------------------------t: flcam
pa---t: flcam
pare9nt:geOca%YAML:1.m0