// Small text helpers shared by the command line, the CSV writers and the parameter parser.
// All functions are pure and safe to call from any thread.
#ifndef MCSWEEP_COMMON_TEXT_H_
#define MCSWEEP_COMMON_TEXT_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mcsweep {

// The shortest decimal text that reads back as exactly `value` ("0.1", "1e-05", "-200").
// Non-finite values print as "nan", "inf", "-inf".
std::string FormatDouble(double value);

// A table column's cells, each number that needs more than 8 characters (a real: it has a '.'
// or an exponent; integers stay whole) printed with the fewest significant digits, 4 or more,
// that keep the column's distinct values distinct: 0.07024823179234313 as "0.07025" when that
// tells it from the others. Every other cell as it is. For terminals; CSV and JSON keep
// FormatDouble's exact text.
std::vector<std::string> ShortNumbers(std::vector<std::string> cells);

// Scores as tables and pages print them, by their size: each with at least 4 significant digits
// and at least one decimal ("-171.1", "-25000.0", "-0.1234"), more where two different values
// would read the same ("-0.1234" and "-0.12345" for -0.12341 and -0.12345); "" for NaN. Every
// view prints its scores through here, so the same score reads the same everywhere.
std::vector<std::string> FormatScores(const std::vector<double>& values);
// One score alone, likewise.
std::string FormatScore(double value);

// A rate, short: "950", "12.3k", "4.56M".
std::string FormatRate(double per_second);

// "1 thread", "2 threads", "0 threads": `n` and `word`, with an "s" unless `n` is 1.
std::string Plural(int64_t n, std::string_view word);

// `value` with printf's "%.17g".
std::string FormatDouble17(double value);

// Whole-string parses: nullopt when `text` is empty, has trailing characters or is out of range.
std::optional<double> ParseDouble(std::string_view text);
std::optional<int64_t> ParseInt(std::string_view text);

// The offset of the first byte of `text` that is not UTF-8 (RFC 3629: no overlong forms, no
// surrogates, nothing past U+10FFFF) or is NUL; nullopt when there is none.
std::optional<size_t> FirstNonUtf8(std::string_view text);

// `text` as valid UTF-8, for a protobuf `string` or a page: each byte that is not part of a
// character (by FirstNonUtf8's rule, NUL included) becomes '?'. The size does not change.
std::string ValidUtf8(std::string_view text);

// The first (last) at most `max_bytes` of `text`, cut between characters, as ValidUtf8 makes
// it: a cut never splits a character, however the text was made.
std::string Utf8Head(std::string_view text, size_t max_bytes);
std::string Utf8Tail(std::string_view text, size_t max_bytes);

// Splits on `sep`, keeping empty fields.
std::vector<std::string> Split(std::string_view text, char sep);

// The one of `choices` nearest to `word` by edit distance, when it is at most 2 edits away and
// nearer than any other ("btach_size" -> "batch_size", a swap counting as one edit).
std::optional<std::string> Nearest(std::string_view word, const std::vector<std::string>& choices);

// `text` without leading and trailing ASCII whitespace.
std::string_view Trim(std::string_view text);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_TEXT_H_
