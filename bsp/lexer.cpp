#include "bsp/lexer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <type_traits>

#include "bsp/error.h"
#include "bsp/text.h"

namespace bsp {

template <typename T> std::optional<T> parseWholeNumber(std::string_view text) {
    const char* begin = text.data();
    const char* end = begin + text.size();
    if (begin != end && *begin == '+') ++begin; // from_chars rejects a leading '+'
    T value{};
    const auto result = std::from_chars(begin, end, value);
    if (result.ec != std::errc() || result.ptr != end) return std::nullopt;
    if constexpr (std::is_floating_point_v<T>)
        if (!std::isfinite(value)) return std::nullopt;
    return value;
}

template std::optional<int> parseWholeNumber<int>(std::string_view);
template std::optional<float> parseWholeNumber<float>(std::string_view);
template std::optional<double> parseWholeNumber<double>(std::string_view);

Lexer::Lexer(std::string_view text, std::string name, const LexerRules& rules)
    : text_(text), name_(std::move(name)), rules_(rules) {
    if (rules_.quoteEndsWord && rules_.quotes == LexerRules::Quotes::None) rules_.quoteEndsWord = false;
    if (rules_.nul == LexerRules::Nul::EndsText)
        if (const size_t nul = text_.find('\0'); nul != std::string_view::npos) text_ = text_.substr(0, nul);
    if (rules_.readAhead) read();
}

const Token& Lexer::peek() {
    if (!hasNext_) read();
    return next_;
}

Token Lexer::take() {
    const Token token = peek();
    hasNext_ = false;
    if (rules_.readAhead) read();
    return token;
}

Token Lexer::expect(std::string_view what) {
    const Token token = take();
    if (!token.is(what)) fail(token.line, "expected '" + std::string(what) + "', found " + describe(token));
    return token;
}

void Lexer::fail(int line, const std::string& problem) const {
    throw FormatError(name_, "line " + std::to_string(line) + ": " + problem);
}

std::string Lexer::describe(const Token& token) {
    if (token.end) return "end of file";
    return quotedForMessage(token.text);
}

bool Lexer::isSpaceHere(char c) const {
    return isSpace(c) || (c == '\0' && rules_.nul == LexerRules::Nul::Space);
}

bool Lexer::endsWord(char c) const {
    if (isSpaceHere(c)) return true;
    if (rules_.splitBraces && (c == '{' || c == '}')) return true;
    if (rules_.quoteEndsWord && c == '"') return true;
    return c == '\0' && rules_.nul == LexerRules::Nul::EndsTextOutsideComments;
}

void Lexer::skipSpaceAndComments() {
    while (pos_ < text_.size()) {
        const char c = text_[pos_];
        const char after = pos_ + 1 < text_.size() ? text_[pos_ + 1] : ' ';
        if (c == '\n') {
            ++line_;
            ++pos_;
        } else if (isSpaceHere(c)) {
            ++pos_;
        } else if (c == '/' && after == '/') { // to the end of the line; the '\n' counts on the next turn
            const size_t eol = text_.find('\n', pos_);
            pos_ = eol == std::string_view::npos ? text_.size() : eol;
        } else if (c == '/' && after == '*' && rules_.blockComments) {
            skipBlockComment();
        } else {
            break;
        }
    }
}

void Lexer::skipBlockComment() {
    const size_t close = text_.find("*/", pos_ + 2);
    const size_t stop = close == std::string_view::npos ? text_.size() : close + 2;
    if (close == std::string_view::npos) unterminatedCommentLine_ = line_;
    line_ += int(std::count(text_.begin() + pos_, text_.begin() + stop, '\n'));
    pos_ = stop;
}

// The opening quote is at pos_.
void Lexer::readQuoted() {
    const size_t start = pos_ + 1;
    next_.quoted = true;
    if (rules_.quotes == LexerRules::Quotes::ToQuote) {
        const size_t close = text_.find('"', start);
        if (close == std::string_view::npos) fail(line_, "unterminated quoted string");
        next_.text = text_.substr(start, close - start);
        line_ += int(std::count(next_.text.begin(), next_.text.end(), '\n'));
        pos_ = close + 1;
        return;
    }
    pos_ = start;
    while (pos_ < text_.size() && text_[pos_] != '"' && text_[pos_] != '\n')
        ++pos_;
    next_.text = text_.substr(start, pos_ - start);
    if (pos_ < text_.size() && text_[pos_] == '"') ++pos_; // the line's end stays for the line count
}

void Lexer::read() {
    skipSpaceAndComments();
    next_ = Token{};
    next_.line = line_;
    hasNext_ = true;
    if (pos_ >= text_.size() ||
        (text_[pos_] == '\0' && rules_.nul == LexerRules::Nul::EndsTextOutsideComments)) {
        next_.end = true;
        return;
    }
    const char c = text_[pos_];
    if (rules_.splitBraces && (c == '{' || c == '}')) {
        next_.text = text_.substr(pos_++, 1);
        return;
    }
    if (c == '"' && rules_.quotes != LexerRules::Quotes::None) {
        readQuoted();
        return;
    }
    // As in the engine, "//" only starts a comment at the start of a token: inside a word it is text.
    const size_t start = pos_++; // the first character is never one that ends a word (see above)
    while (pos_ < text_.size() && !endsWord(text_[pos_]))
        ++pos_;
    next_.text = text_.substr(start, pos_ - start);
}

} // namespace bsp
