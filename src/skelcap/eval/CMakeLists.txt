skelcap_add_stage(eval DEPS skelcap_io skelcap_core nlohmann_json::nlohmann_json)
