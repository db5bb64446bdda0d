# Test-only stages that may not have sources yet are linked when they exist.
set(medial_test_deps "")
foreach(t skelcap_synth skelcap_silhouette skelcap_io)
  if(TARGET ${t})
    list(APPEND medial_test_deps ${t})
  endif()
endforeach()
skelcap_add_stage(medial DEPS skelcap_hull skelcap_io skelcap_core PRIVATE_DEPS CGAL::CGAL
                  TEST_DEPS ${medial_test_deps})
