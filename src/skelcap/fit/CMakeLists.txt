skelcap_add_stage(fit DEPS skelcap_body skelcap_core PRIVATE_DEPS Ceres::ceres)
