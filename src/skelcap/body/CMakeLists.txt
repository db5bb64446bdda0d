skelcap_add_stage(body DEPS skelcap_core tomlplusplus::tomlplusplus TEST_DEPS skelcap_synth)
