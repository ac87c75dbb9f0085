trackpick_test(perception_geometry_test SOURCES mesh_test.cpp raster_test.cpp stable_poses_test.cpp
  DEPS trackpick::perception TIMEOUT 120)
trackpick_test(perception_db_test SOURCES model_db_test.cpp DEPS trackpick::perception TIMEOUT 240)
trackpick_test(perception_recognizer_test SOURCES recognizer_test.cpp DEPS trackpick::perception TIMEOUT 300)
trackpick_test(perception_calibration_test SOURCES calibration_test.cpp DEPS trackpick::perception TIMEOUT 240)
trackpick_test(perception_snapshot_test SOURCES snapshot_test.cpp DEPS trackpick::perception TIMEOUT 60)
trackpick_test(perception_plane_fit_test SOURCES plane_fit_test.cpp DEPS trackpick::perception TIMEOUT 60)
trackpick_test(perception_distortion_test SOURCES distortion_rays_test.cpp
  DEPS trackpick::perception TIMEOUT 60)
