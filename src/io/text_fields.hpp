// The values of a text point set's lines: which characters separate them (blanks, commas,
// semicolons), whether commas are decimal points, and how a header's names split. Decided once
// per file by its first data line that holds a ';' or a ',' (see src/io/text.cpp).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace vbnoise::io::detail {

/// What separates the values of a data line.
enum class Separators {
  undecided,          // no data line has held a ';' or a ',' yet: blanks and commas
  blanks_and_commas,  // "1.5,2,3", "1.5, 2, 3", "1.5 2 3"
  blanks,             // "1,5<TAB>2<TAB>3,25": commas are decimal points
  semicolons,         // "1,5;2;3,25": commas are decimal points, blanks around values trimmed
};

/// Whether commas are decimal points under `separators`.
bool decimal_commas(Separators separators);

/// The separators that data `line` shows:
/// - semicolons when it holds a ';';
/// - undecided when it holds no ','; else
/// - blanks_and_commas when it has fewer than two blank-separated values, or a comma beside a
///   blank or a non-digit ("1, 2, 3", a padded CSV);
/// - else (every comma between two digits, inside a blank-separated value) blanks when no value
///   holds two commas and the line no '.' ("1,5<TAB>2<TAB>3,25");
/// - else the line is ambiguous ("1.234,56<TAB>7", "5,123,456<TAB>7": a thousands grouping, or a
///   point and a separator?): `ambiguous` is set to such a value, which the caller refuses.
Separators separators_of(std::string_view line, std::string_view& ambiguous);

/// The values of `line` under `separators`, blanks trimmed; runs of separators count as one.
void split_fields(std::string_view line, Separators separators,
                  std::vector<std::string_view>& fields);

/// parse_double, with a decimal comma read as a point under decimal `separators`.
bool parse_value(std::string_view token, Separators separators, double& value);

/// The names of `header` (a header line, or a comment's text), split as data line `data` shows:
/// at its ';', else at its tabs, else at its commas when they separate, so that "Gps Time" stays
/// one name. When the header holds none of that separator: at blanks, commas and semicolons.
std::vector<std::string> header_names(std::string_view header, std::string_view data,
                                      Separators separators, std::size_t columns);

/// Whether every value of `line`, split at blanks, commas and semicolons, is a non-number (a
/// header such as "x,y,z" or "X;Y;Z"); false for a line with no value.
bool all_names(std::string_view line);

}  // namespace vbnoise::io::detail
