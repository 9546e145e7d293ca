# The job runner: jobs as child processes (`artiqn run-job`), queued beyond max_jobs, supervised
# for heartbeats and cancel grace, and the protocol they speak (job_protocol.h, job_event.h). No
# HTTP, no SQLite: the server wires it to both.
add_library(artiqn_jobs STATIC job_event.cc job_runner.cc)
target_include_directories(artiqn_jobs PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_jobs PUBLIC engine_core nlohmann_json::nlohmann_json Threads::Threads PRIVATE artiqn_flags)
