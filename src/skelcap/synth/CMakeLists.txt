skelcap_add_stage(synth DEPS skelcap_io skelcap_core ${OpenCV_LIBS} TBB::tbb nlohmann_json::nlohmann_json PNG::PNG)
