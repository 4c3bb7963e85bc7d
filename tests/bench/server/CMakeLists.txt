# Server benchmarks are black-box scripts against the real bc-server (wrk + Python stdlib), run by
# hand (not part of ctest): see docs/server.md "Benchmarks".
