skelcap_add_stage(io DEPS skelcap_core ${OpenCV_LIBS} nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus PkgConfig::LIBDEFLATE TEST_DEPS PNG::PNG)
