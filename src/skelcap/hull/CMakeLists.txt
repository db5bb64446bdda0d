skelcap_add_stage(hull DEPS skelcap_core ${OpenCV_LIBS} PRIVATE_DEPS CGAL::CGAL TEST_DEPS skelcap_synth skelcap_silhouette skelcap_io)
