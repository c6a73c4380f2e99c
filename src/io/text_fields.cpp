#include "text_fields.hpp"

#include <algorithm>

#include "formats.hpp"

namespace vbnoise::io::detail {
namespace {

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

bool comma_between_digits(std::string_view value, std::size_t at) {
  return at > 0 && at + 1 < value.size() && is_digit(value[at - 1]) && is_digit(value[at + 1]);
}

/// Any of blanks, ',' and ';': for lines before the decision, and for headers.
bool is_any_separator(char c) {
  return is_blank(c) || c == ',' || c == ';';
}

bool is_separator(char c, Separators separators) {
  switch (separators) {
    case Separators::semicolons:
      return c == ';';
    case Separators::blanks:
      return is_blank(c);
    case Separators::undecided:
    case Separators::blanks_and_commas:
      break;
  }
  return is_blank(c) || c == ',';
}

std::string_view trim_blanks(std::string_view text) {
  while (!text.empty() && is_blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_blank(text.back())) text.remove_suffix(1);
  return text;
}

template <typename IsSeparator>
void split_at(std::string_view line, IsSeparator is_separator,
              std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_separator(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_separator(line[i])) ++i;
    const std::string_view field = trim_blanks(line.substr(start, i - start));
    if (!field.empty()) fields.push_back(field);
  }
}

}  // namespace

bool decimal_commas(Separators separators) {
  return separators == Separators::blanks || separators == Separators::semicolons;
}

Separators separators_of(std::string_view line, std::string_view& ambiguous) {
  if (line.find(';') != std::string_view::npos) return Separators::semicolons;
  if (line.find(',') == std::string_view::npos) return Separators::undecided;
  std::vector<std::string_view> values;
  split_blanks(line, values);
  if (values.size() < 2) return Separators::blanks_and_commas;  // "1,2,3", "1.5,2,3"
  bool decimal = line.find('.') == std::string_view::npos;
  for (std::string_view value : values) {
    const std::size_t at = value.find(',');
    if (at == std::string_view::npos) continue;
    if (comma_between_digits(value, at) && value.find('.') != std::string_view::npos) {
      ambiguous = value;
    }
    if (!comma_between_digits(value, at) || value.find(',', at + 1) != std::string_view::npos) {
      decimal = false;  // "1, 2, 3" or "1,2 3,4,5"
    }
  }
  return decimal ? Separators::blanks : Separators::blanks_and_commas;
}

void split_fields(std::string_view line, Separators separators,
                  std::vector<std::string_view>& fields) {
  split_at(
      line, [separators](char c) { return is_separator(c, separators); }, fields);
}

bool parse_value(std::string_view token, Separators separators, double& value) {
  if (!decimal_commas(separators) || token.find(',') == std::string_view::npos) {
    return parse_double(token, value);
  }
  std::string dotted(token);
  std::replace(dotted.begin(), dotted.end(), ',', '.');
  return parse_double(dotted, value);
}

std::vector<std::string> header_names(std::string_view header, std::string_view data,
                                      Separators separators, std::size_t columns) {
  std::vector<std::string_view> fields;
  const auto at = [&](char separator) {
    split_at(
        header, [separator](char c) { return c == separator; }, fields);
  };
  if (data.find(';') != std::string_view::npos) {
    at(';');
  } else if (data.find('\t') != std::string_view::npos) {
    at('\t');
  } else if (data.find(',') != std::string_view::npos && !decimal_commas(separators)) {
    at(',');
  }
  if (fields.size() != columns) split_at(header, is_any_separator, fields);
  return {fields.begin(), fields.end()};
}

bool all_names(std::string_view line) {
  std::vector<std::string_view> fields;
  split_at(line, is_any_separator, fields);
  double ignored;
  return !fields.empty() && std::none_of(fields.begin(), fields.end(), [&](std::string_view f) {
    return parse_double(f, ignored);
  });
}

}  // namespace vbnoise::io::detail
