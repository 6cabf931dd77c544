// A seeded mutation driver for the fuzz harnesses (tests/fuzz/fuzz_<reader>.cpp): it links the
// same LLVMFuzzerTestOneInput as libFuzzer does, so the harnesses run with any compiler, as a
// short run in the test suite.
//
//   fuzz_driver_<reader> CORPUS_DIR [--seconds S] [--runs N] [--seed K] [--timeout T]
//
// Every corpus file is run once as it is, then mutants of them until S seconds or N runs
// (whichever comes first): bit flips, byte overwrites, byte inserts and deletes, truncations,
// splices of two corpus files, overwrites of aligned binary words with boundary values and
// rewrites of decimal numbers in text with boundary values. The sequence of inputs depends only
// on the seed and the corpus (a deterministic PRNG), so a reported run reproduces. On a crash
// (a signal) or a hang (no return within T seconds) it writes the input to
// fuzz-crash-<reader>-<run>.bin in the working directory and exits non-zero, as it does for an
// exception the harness let through.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

// splitmix64: small, fast, and the same sequence on every platform.
class prng {
 public:
  explicit prng(std::uint64_t seed) : m_s(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (m_s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n), n > 0.
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }

 private:
  std::uint64_t m_s;
};

using bytes = std::vector<std::uint8_t>;

// The input in flight, for the crash handler (written with async-signal-safe calls only).
const bytes* g_current = nullptr;
char g_crash_path[512] = "fuzz-crash.bin";

void save_current() {
  if (!g_current) return;
  const int fd = ::open(g_crash_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return;
  std::size_t done = 0;
  while (done < g_current->size()) {
    const auto n = ::write(fd, g_current->data() + done, g_current->size() - done);
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
}

extern "C" void on_signal(int sig) {
  save_current();
  const char* msg = sig == SIGALRM
                        ? "mutation driver: hang (input did not return in time), input saved to "
                        : "mutation driver: crash (signal), input saved to ";
  (void)!::write(2, msg, std::strlen(msg));
  (void)!::write(2, g_crash_path, std::strlen(g_crash_path));
  (void)!::write(2, "\n", 1);
  std::signal(sig == SIGALRM ? SIGABRT : sig, SIG_DFL);
  std::raise(sig == SIGALRM ? SIGABRT : sig);
}

const std::uint64_t boundary_words[] = {
    0,
    1,
    2,
    0x7f,
    0x80,
    0xff,
    0x7fff,
    0xffff,
    0x7fffffff,
    0x80000000,
    0xffffffff,
    0x100000000ull,
    0x7fffffffffffffffull,
    0x8000000000000000ull,
    0xffffffffffffffffull,
    0x7ff8000000000000ull,  // NaN
    0x7ff0000000000000ull,  // +inf
    0xfff0000000000000ull,  // -inf
    0xbff0000000000000ull,  // -1.0
    0x8000000000000000ull,  // -0.0
    0x0000000000000001ull,  // smallest denormal
    0x7fefffffffffffffull,  // largest double
};

const char* const boundary_numbers[] = {
    "0",
    "-0",
    "1",
    "-1",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "1e308",
    "1e309",
    "-1e309",
    "4e-324",
    "1e-320",
    "2147483648",
    "4294967295",
    "4294967296",
    "-2147483649",
    "18446744073709551615",
    "18446744073709551616",
    "9999999999999999999999",
    "0x10",
    "1e",
    "",
    "+",
    ".",
    "1..2",
    "00000000000000000000000000000001",
};

// Iterator at position k of b.
bytes::iterator at_pos(bytes& b, std::size_t k) {
  return b.begin() + static_cast<std::ptrdiff_t>(k);
}

bool is_num_char(std::uint8_t c) {
  return (c >= '0' && c <= '9') || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E';
}

void mutate_once(bytes& b, const std::vector<bytes>& corpus, prng& r) {
  switch (r.below(9)) {
    case 0:  // flip a bit
      if (!b.empty()) b[r.below(b.size())] ^= static_cast<std::uint8_t>(1u << r.below(8));
      break;
    case 1:  // overwrite a byte
      if (!b.empty()) b[r.below(b.size())] = static_cast<std::uint8_t>(r.next());
      break;
    case 2: {  // insert bytes (random or a copy of a piece of the input)
      const std::size_t at = r.below(b.size() + 1);
      const std::size_t n = 1 + r.below(8);
      bytes ins(n);
      for (auto& c : ins)
        c = static_cast<std::uint8_t>(b.empty() || r.below(2) ? r.next() : b[r.below(b.size())]);
      b.insert(at_pos(b, at), ins.begin(), ins.end());
      break;
    }
    case 3: {  // delete a range
      if (b.empty()) break;
      const std::size_t at = r.below(b.size());
      const std::size_t n = std::min(b.size() - at, 1 + r.below(16));
      b.erase(at_pos(b, at), at_pos(b, at + n));
      break;
    }
    case 4:  // truncate
      b.resize(r.below(b.size() + 1));
      break;
    case 5: {  // splice: this input's head with another corpus file's tail
      const bytes& other = corpus[r.below(corpus.size())];
      const std::size_t cut = r.below(b.size() + 1);
      const std::size_t from = r.below(other.size() + 1);
      b.resize(cut);
      b.insert(b.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
      break;
    }
    case 6: {  // an aligned 4- or 8-byte word set to a boundary value
      const std::size_t w = r.below(2) ? 8 : 4;
      if (b.size() < w) break;
      const std::size_t at = r.below(b.size() / w) * w;
      const std::uint64_t v = boundary_words[r.below(std::size(boundary_words))];
      std::memcpy(b.data() + at, &v, w);  // the low bytes on a little-endian machine
      break;
    }
    case 7: {  // a number in text replaced by a boundary value
      if (b.empty()) break;
      std::size_t at = r.below(b.size());
      while (at < b.size() && !(b[at] >= '0' && b[at] <= '9')) ++at;
      if (at == b.size()) break;
      std::size_t lo = at, hi = at;
      while (lo > 0 && is_num_char(b[lo - 1])) --lo;
      while (hi < b.size() && is_num_char(b[hi])) ++hi;
      const char* s = boundary_numbers[r.below(std::size(boundary_numbers))];
      b.erase(at_pos(b, lo), at_pos(b, hi));
      b.insert(at_pos(b, lo), s, s + std::strlen(s));
      break;
    }
    default: {  // duplicate a line (text) or a range (binary)
      if (b.empty()) break;
      const std::size_t at = r.below(b.size());
      const std::size_t n = std::min(b.size() - at, 1 + r.below(64));
      const bytes piece(at_pos(b, at), at_pos(b, at + n));
      b.insert(at_pos(b, r.below(b.size() + 1)), piece.begin(), piece.end());
      break;
    }
  }
}

int usage() {
  std::fprintf(stderr, "usage: fuzz_driver_<reader> CORPUS_DIR [--seconds S] [--runs N] [--seed K] "
                       "[--timeout T]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::filesystem::path dir = argv[1];
  double seconds = 3;
  std::uint64_t max_runs = 1000000;
  std::uint64_t seed = 1;
  unsigned timeout = 20;
  for (int k = 2; k + 1 < argc; k += 2) {
    const std::string opt = argv[k];
    if (opt == "--seconds") seconds = std::atof(argv[k + 1]);
    else if (opt == "--runs") max_runs = std::strtoull(argv[k + 1], nullptr, 10);
    else if (opt == "--seed") seed = std::strtoull(argv[k + 1], nullptr, 10);
    else if (opt == "--timeout") timeout = static_cast<unsigned>(std::atoi(argv[k + 1]));
    else return usage();
  }
  if ((argc - 2) % 2 != 0) return usage();
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.is_regular_file()) files.push_back(e.path());
  if (ec || files.empty()) {
    std::fprintf(stderr, "mutation driver: no corpus files in '%s'\n", dir.string().c_str());
    return 2;
  }
  std::sort(files.begin(), files.end());
  std::vector<bytes> corpus;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    corpus.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string reader = std::filesystem::path(argv[0]).filename().string();
  for (int sig : {SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL, SIGALRM}) std::signal(sig, on_signal);

  prng r(seed);
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t runs = 0;
  bytes input;
  auto run_one = [&](const bytes& b) {
    std::snprintf(g_crash_path, sizeof(g_crash_path), "fuzz-crash-%s-%llu.bin", reader.c_str(),
                  static_cast<unsigned long long>(runs));
    g_current = &b;
    ::alarm(timeout);
    try {
      LLVMFuzzerTestOneInput(b.data(), b.size());
    } catch (const std::exception& e) {
      save_current();
      std::fprintf(stderr,
                   "mutation driver: run %llu: unexpected exception: %s (input saved to %s)\n",
                   static_cast<unsigned long long>(runs), e.what(), g_crash_path);
      std::exit(1);
    } catch (...) {
      save_current();
      std::fprintf(stderr,
                   "mutation driver: run %llu: unexpected non-standard exception "
                   "(input saved to %s)\n",
                   static_cast<unsigned long long>(runs), g_crash_path);
      std::exit(1);
    }
    ::alarm(0);
    g_current = nullptr;
    ++runs;
  };
  for (const auto& b : corpus) run_one(b);
  while (runs < max_runs) {
    if ((runs & 15) == 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= seconds)
      break;
    input = corpus[r.below(corpus.size())];
    const std::size_t n = 1 + r.below(4);
    for (std::size_t k = 0; k < n; ++k) mutate_once(input, corpus, r);
    run_one(input);
  }
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("mutation driver %s: %llu runs (%zu corpus files, seed %llu) in %.1f s, "
              "no findings\n",
              reader.c_str(), static_cast<unsigned long long>(runs), corpus.size(),
              static_cast<unsigned long long>(seed), took);
  return 0;
}
