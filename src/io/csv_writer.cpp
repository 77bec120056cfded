#include "cats/io/csv_writer.hpp"

#include <bit>
#include <cstdint>
#include <cstring>

#include <fmt/format.h>

namespace cats {

namespace {

constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

// The decimal digits of n (at most 17 for a double's shortest significand) right-aligned in
// buf[0, 20); returns the first digit's index.
inline int write_digits(std::uint64_t n, char (&buf)[20]) noexcept {
  int i = 20;
  while (n >= 100) {
    const auto pair = static_cast<unsigned>(n % 100);
    n /= 100;
    i -= 2;
    std::memcpy(buf + i, kDigitPairs + 2 * pair, 2);
  }
  if (n >= 10) {
    i -= 2;
    std::memcpy(buf + i, kDigitPairs + 2 * n, 2);
  } else {
    buf[--i] = static_cast<char>('0' + n);
  }
  return i;
}

}  // namespace

// The same bytes as fmt::format("{}", v) (fmt 9's write_float with default specs: general
// format, exponent notation below 1e-4 and from 1e16 on, at least two exponent digits), from the
// same shortest digits (fmt's dragonbox), written without fmt's generic padding, grouping and
// locale machinery: 423 -> ~150 instructions a value (callgrind, paper.toml pid run). A changed fmt
// that formats differently fails tests/test_stream.cpp CsvNumbers.
char* format_shortest(double v, char* out) noexcept {
  auto bits = std::bit_cast<std::uint64_t>(v);
  constexpr std::uint64_t kSign = std::uint64_t{1} << 63;
  constexpr std::uint64_t kExponent = std::uint64_t{0x7ff} << 52;
  if (bits & kSign) {
    *out++ = '-';
    bits &= ~kSign;
  }
  if ((bits & kExponent) == kExponent) {
    std::memcpy(out, (bits & ~kExponent) != 0 ? "nan" : "inf", 3);
    return out + 3;
  }
  const auto dec = fmt::detail::dragonbox::to_decimal(std::bit_cast<double>(bits));
  char buf[20];
  const int first = write_digits(dec.significand, buf);
  const int size = 20 - first;
  const char* digits = buf + first;
  const int output_exp = dec.exponent + size - 1;
  if (output_exp < -4 || output_exp >= 16) {  // d[.ddd]e±XX
    *out++ = digits[0];
    if (size > 1) {
      *out++ = '.';
      std::memcpy(out, digits + 1, static_cast<std::size_t>(size - 1));
      out += size - 1;
    }
    *out++ = 'e';
    int e = output_exp;
    if (e < 0) {
      *out++ = '-';
      e = -e;
    } else {
      *out++ = '+';
    }
    if (e >= 100) {
      *out++ = static_cast<char>('0' + e / 100);
      e %= 100;
    }
    std::memcpy(out, kDigitPairs + 2 * e, 2);
    return out + 2;
  }
  if (dec.exponent >= 0) {  // 1234e5 -> 123400000
    std::memcpy(out, digits, static_cast<std::size_t>(size));
    out += size;
    std::memset(out, '0', static_cast<std::size_t>(dec.exponent));
    return out + dec.exponent;
  }
  const int integral = dec.exponent + size;
  if (integral > 0) {  // 1234e-2 -> 12.34
    std::memcpy(out, digits, static_cast<std::size_t>(integral));
    out += integral;
    *out++ = '.';
    std::memcpy(out, digits + integral, static_cast<std::size_t>(size - integral));
    return out + (size - integral);
  }
  *out++ = '0';  // 1234e-6 -> 0.001234
  *out++ = '.';
  std::memset(out, '0', static_cast<std::size_t>(-integral));
  out += -integral;
  std::memcpy(out, digits, static_cast<std::size_t>(size));
  return out + size;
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
