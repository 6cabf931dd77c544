# sample_prep: wall time, steps and quality of the paper's bonded rock sample
# (lab::prepare_rock_sample; docs/performance.md, "Sample preparation"). A program, never a
# timed test.
add_executable(sample_prep main.cpp)
target_link_libraries(sample_prep PRIVATE lithodem_dev CLI11::CLI11)
