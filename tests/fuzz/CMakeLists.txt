# libFuzzer targets, one per reader of bytes from outside (docs/fuzzing.md lists them with what
# they feed in). Built only with ARTIQN_FUZZ=ON, by clang with the sanitizers of
# fuzz_flags.cmake; `cmake --build build-fuzz --target artiqn_fuzz` builds them all and only
# what they link. scripts/fuzz runs each one over its corpus in corpus/<name>/ (with
# dict/<name>.dict when there is one).
add_custom_target(artiqn_fuzz)

function(artiqn_fuzz_target name)
  add_executable(${name} ${name}.cc)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN} artiqn_flags)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_dependencies(artiqn_fuzz ${name})
endfunction()

artiqn_fuzz_target(train_config_fuzz engine_rl)
artiqn_fuzz_target(eval_spec_fuzz engine_rl)
artiqn_fuzz_target(map_json_fuzz engine_env)
artiqn_fuzz_target(model_file_fuzz engine_rl)
artiqn_fuzz_target(flight_config_fuzz artiqn_flight)
artiqn_fuzz_target(job_spec_fuzz artiqn_job_spec)
artiqn_fuzz_target(sweep_spec_fuzz artiqn_job_spec)
artiqn_fuzz_target(job_event_fuzz artiqn_jobs)
artiqn_fuzz_target(slurm_protocol_fuzz artiqn_jobs)
artiqn_fuzz_target(ws_query_fuzz artiqn_ws_query)
artiqn_fuzz_target(crtp_decoders_fuzz hw)
artiqn_fuzz_target(link_uri_fuzz hw)
artiqn_fuzz_target(fake_firmware_fuzz hw)
# The emulator's firmware is private to hw/ (hw/src); only its test-side users reach in.
target_include_directories(fake_firmware_fuzz PRIVATE ${CMAKE_SOURCE_DIR}/hw/src)
artiqn_fuzz_target(radio_link_fuzz hw)
artiqn_fuzz_target(checkpoint_fuzz engine_rl)
