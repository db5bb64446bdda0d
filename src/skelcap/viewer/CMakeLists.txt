skelcap_add_stage(viewer DEPS skelcap_silhouette skelcap_medial skelcap_hull skelcap_io skelcap_core nlohmann_json::nlohmann_json ${OpenCV_LIBS} TEST_DEPS skelcap_synth)
# The page skelcap-viewer.js + index.html is built by web/CMakeLists.txt; the
# library records where, and depends on it so that building skelcap builds it.
target_compile_definitions(skelcap_viewer PRIVATE SKELCAP_VIEWER_BUNDLE_DIR="${SKELCAP_WEB_DIST_DIR}")
add_dependencies(skelcap_viewer skelcap_web)
