# Tests of the vsa math layer: models, plant, DDP, MPC, closed-loop scenarios.
sotvsa_add_test(test_vsa_models SOURCES test_vsa_models.cpp LIBS sotvsa_vsa_math)
sotvsa_add_test(test_vsa_ddp SOURCES test_vsa_ddp.cpp LIBS sotvsa_vsa_math)
sotvsa_add_benchmark(bench_vsa SOURCES bench_vsa.cpp LIBS sotvsa_vsa_math)
sotvsa_add_test(test_vsa_scenarios SOURCES test_vsa_scenarios.cpp LIBS sotvsa_vsa_math)
