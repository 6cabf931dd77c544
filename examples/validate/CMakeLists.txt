lithodem_add_example(validate main.cpp)
lithodem_example_mpi(validate)
