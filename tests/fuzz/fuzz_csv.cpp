// Fuzz harness of io/csv.hpp: parse_csv() of the input text (and every cell as a number),
// then the readers behind a resumed time series: truncate_csv_after() and csv_writer opened
// in append mode on the input as a file.
#include "fuzz_support.hpp"

#include <lithodem/io/csv.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fz = lithodem::fuzz;
  namespace io = lithodem::io;
  fz::run_reader([&] {
    const io::csv_table t = io::parse_csv(fz::as_text(data, size), ',', "fuzz input");
    for (std::size_t r = 0; r < t.rows(); ++r)
      for (std::size_t c = 0; c < t.columns().size(); ++c) {
        try {
          (void)t.number(r, c);
        } catch (const lithodem::io_error&) {
        }
      }
    if (t.has_column("time_s")) (void)t.column_index("time_s");
  });
  const auto& path = fz::scratch_file("series.csv");
  fz::write_input(path, data, size);
  fz::run_reader([&] { (void)io::truncate_csv_after(path, "time_s", 0.5); });
  fz::write_input(path, data, size);
  return fz::run_reader([&] {
    io::csv_options o;
    o.append = true;
    io::csv_writer w(path, {"time_s", "step", "label"}, o);
    w.row({1.0, 2, "x"});
    w.flush();
  });
}
