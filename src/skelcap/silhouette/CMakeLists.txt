skelcap_add_stage(silhouette DEPS skelcap_core ${OpenCV_LIBS})
