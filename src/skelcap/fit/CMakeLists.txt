skelcap_add_stage(fit DEPS skelcap_body skelcap_core PRIVATE_DEPS Ceres::ceres
                  TEST_DEPS skelcap_synth skelcap_silhouette skelcap_hull skelcap_medial skelcap_io)
