skelcap_add_stage(medial DEPS skelcap_hull skelcap_io skelcap_core PRIVATE_DEPS CGAL::CGAL
                  TEST_DEPS skelcap_synth skelcap_silhouette)
