parts:
  - name: ghost
    mesh: ghost.stl
