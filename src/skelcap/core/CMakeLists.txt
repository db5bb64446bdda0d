skelcap_add_stage(core DEPS Eigen3::Eigen TEST_DEPS ${OpenCV_LIBS})
