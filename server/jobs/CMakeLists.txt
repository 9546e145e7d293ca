# The job runners and the protocol they speak: local jobs as child processes (`artiqn run-job`),
# queued beyond max_jobs, supervised for heartbeats and cancel grace; Slurm jobs through sbatch,
# squeue, scontrol and scancel; the job protocol (job_protocol.h, job_event.h) and the tokens of
# remote jobs. No HTTP, no SQLite: the server wires them to both.
find_package(OpenSSL REQUIRED)  # OpenSSL::Crypto: SHA-256 and the token's random bytes
add_library(artiqn_jobs STATIC job_event.cc job_runner.cc job_token.cc run_command.cc
                               slurm_executor.cc slurm_protocol.cc)
target_include_directories(artiqn_jobs PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_jobs PUBLIC engine_core nlohmann_json::nlohmann_json Threads::Threads
                                  PRIVATE OpenSSL::Crypto artiqn_flags)
