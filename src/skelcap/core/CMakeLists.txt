skelcap_add_library(core
  SOURCES error.cc types.cc camera.cc polygon.cc data_dir.cc
  DEPS Eigen3::Eigen)

skelcap_add_test(core camera_test DEPS skelcap_core ${OpenCV_LIBS})
skelcap_add_test(core polygon_test DEPS skelcap_core)
