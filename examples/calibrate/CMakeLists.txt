lithodem_add_example(calibrate main.cpp)
lithodem_example_mpi(calibrate)
