#include "cats/io/csv_writer.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <cstring>

namespace cats {
namespace {

// "00" .. "99": two digits per division.
constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222"
    "324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626"
    "364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

void copy_pair(char* to, unsigned pair) noexcept { std::memcpy(to, kDigitPairs + 2 * pair, 2); }

}  // namespace

// fmt's "{}" is the shortest round-trip digits (Dragonbox) laid out by fmt's
// general rule: fixed notation for decimal exponents -4 ..< 16, else
// d[.ddd]e±XX. fmt's own layout (generic over iterators, with digit grouping)
// cost more than the digits themselves; this writes the same bytes from the
// same digits (tests/test_stream.cpp checks it against fmt::format("{}") on
// 3·10^5 values of every exponent). Pieces are copied with fixed lengths into a
// scratch line, which is copied out whole (kMaxShortestChars): fixed-size
// copies are a few stores, not library calls.
char* format_shortest(double v, char* out) noexcept {
  char line[64];
  char* o = line;
  if (std::signbit(v)) {
    *o++ = '-';
    v = -v;
  }
  if (!std::isfinite(v)) {
    std::memcpy(o, std::isnan(v) ? "nan" : "inf", 3);
    o += 3;
  } else if (v == 0.0) {
    *o++ = '0';
  } else {
    const auto dec = fmt::detail::dragonbox::to_decimal(v);
    char digits[40];  // the significand's digits end at digits + 20, then slack
    char* const end = digits + 20;
    char* p = end;
    std::uint64_t m = dec.significand;  // at most 17 digits
    if (m >= 100000000) {               // the low 8 digits in 32-bit arithmetic
      auto low = static_cast<std::uint32_t>(m % 100000000);
      m /= 100000000;
      for (int i = 0; i < 4; ++i) {
        p -= 2;
        copy_pair(p, low % 100);
        low /= 100;
      }
      if (m >= 100000000) {
        low = static_cast<std::uint32_t>(m % 100000000);
        m /= 100000000;
        for (int i = 0; i < 4; ++i) {
          p -= 2;
          copy_pair(p, low % 100);
          low /= 100;
        }
      }
    }
    auto rest = static_cast<std::uint32_t>(m);  // < 10^8
    while (rest >= 100) {
      p -= 2;
      copy_pair(p, rest % 100);
      rest /= 100;
    }
    if (rest >= 10) {
      p -= 2;
      copy_pair(p, rest);
    } else {
      *--p = static_cast<char>('0' + rest);
    }
    const auto n = static_cast<int>(end - p);
    const int exp10 = dec.exponent + n - 1;  // of the first digit
    if (exp10 < -4 || exp10 >= 16) {         // d[.ddd]e±XX
      *o++ = p[0];
      if (n > 1) {
        *o++ = '.';
        std::memcpy(o, p + 1, 20);
        o += n - 1;
      }
      *o++ = 'e';
      *o++ = exp10 < 0 ? '-' : '+';
      unsigned e = exp10 < 0 ? static_cast<unsigned>(-exp10) : static_cast<unsigned>(exp10);
      if (e >= 100) {
        *o++ = static_cast<char>('0' + e / 100);
        e %= 100;
      }
      copy_pair(o, e);
      o += 2;
    } else if (dec.exponent >= 0) {  // an integer: the digits, then up to 15 zeros
      std::memcpy(o, p, 20);
      o += n;
      std::memset(o, '0', 16);
      o += dec.exponent;
    } else if (exp10 >= 0) {  // ddd.ddd
      const int whole = exp10 + 1;
      std::memcpy(o, p, 20);
      o += whole;
      *o++ = '.';
      std::memcpy(o, p + whole, 20);
      o += n - whole;
    } else {  // 0.000ddd
      std::memcpy(o, "0.00000", 8);
      o += 2 - exp10 - 1;
      std::memcpy(o, p, 20);
      o += n;
    }
  }
  std::memcpy(out, line, kMaxShortestChars);
  return out + (o - line);
}

CsvTrajectoryWriter::CsvTrajectoryWriter(const std::filesystem::path& file) : out_(file) {}

void CsvTrajectoryWriter::begin(std::span<const std::string> columns, std::size_t /*expected_rows*/) {
  std::string header;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c) header += ',';
    header += columns[c];
  }
  header += '\n';
  out_.append(header);
  line_.resize(columns.size() * (kMaxShortestChars + 1) + 1);
}

void CsvTrajectoryWriter::row(std::span<const double> values) noexcept {
  char* p = line_.data();
  for (std::size_t c = 0; c < values.size(); ++c) {
    if (c) *p++ = ',';
    p = format_shortest(values[c], p);
  }
  *p++ = '\n';
  out_.append_deferred(std::string_view(line_.data(), static_cast<std::size_t>(p - line_.data())));
}

void CsvTrajectoryWriter::end(const RunEnd& how) {
  if (!how.complete) {
    std::string why(how.error.empty() ? std::string_view("stopped early") : how.error);
    for (char& ch : why) {
      if (ch == '\n' || ch == '\r') ch = ' ';
    }
    out_.append(fmt::format("{} {}\n", kIncompleteMarker, why));
  }
  out_.close();
}

}  // namespace cats
