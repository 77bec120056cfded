// libFuzzer target for the scenario loader: every input is a scenario file's bytes.
// A ScenarioError (invalid input, exit 2 in the command) is an expected outcome; any other
// exception, a crash or a sanitizer report is a bug.
//
//   build-asan/tests/fuzz/fuzz_scenario -dict=build-asan/tests/fuzz/scenario.dict CORPUS scenarios
//
// load_scenario reads a path, so each input is written over one file in a private folder,
// preferably on tmpfs (/dev/shm): no file is created or removed per input. Not a memfd's
// /proc/self/fd/N: the loader resolves a CSV `file` relative to the scenario's folder, and
// "/proc/self/fd/0" is this process's standard input. In a private folder, relative paths
// find nothing but the input itself.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <typeinfo>

#include <fcntl.h>
#include <unistd.h>

#include "cats/scenario/scenario.hpp"

namespace {

struct InputFile {
  std::filesystem::path path;
  int fd = -1;
};

InputFile open_input_file() {
  std::string base = "/dev/shm";
  if (::access(base.c_str(), W_OK) != 0) {
    const char* tmp = std::getenv("TMPDIR");
    base = tmp != nullptr && *tmp != '\0' ? tmp : "/tmp";
  }
  std::string templ = base + "/cats-fuzz-XXXXXX";
  if (::mkdtemp(templ.data()) == nullptr) {
    std::perror("fuzz_scenario: mkdtemp");
    std::abort();
  }
  InputFile f;
  f.path = std::filesystem::path(templ) / "input.toml";
  f.fd = ::open(f.path.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (f.fd < 0) {
    std::perror("fuzz_scenario: open");
    std::abort();
  }
  return f;
}

// Never destroyed, so that the exit handler can still remove the folder.
const InputFile& input() {
  static const InputFile* const f = [] {
    auto* made = new InputFile(open_input_file());
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(input().path.parent_path(), ec);
    });
    return made;
  }();
  return *f;
}

void write_all(int fd, const std::uint8_t* data, std::size_t size) {
  if (::ftruncate(fd, 0) != 0) {
    std::perror("fuzz_scenario: ftruncate");
    std::abort();
  }
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    if (n <= 0) {
      std::perror("fuzz_scenario: pwrite");
      std::abort();
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const InputFile& f = input();
  write_all(f.fd, data, size);
  try {
    const cats::Scenario sc = cats::load_scenario(f.path);
    (void)sc;
  } catch (const cats::ScenarioError&) {
    // Expected: invalid input, reported to the user.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_scenario: load_scenario threw %s (not a ScenarioError): %s\n", typeid(e).name(),
                 e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz_scenario: load_scenario threw a non-std exception\n");
    std::abort();
  }
  return 0;
}
