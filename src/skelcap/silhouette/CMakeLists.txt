skelcap_add_stage(silhouette DEPS skelcap_io skelcap_core ${OpenCV_LIBS} TEST_DEPS skelcap_synth)
