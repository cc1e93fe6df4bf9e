#include "bsp/lexer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <type_traits>

#include "bsp/error.h"
#include "bsp/text.h"

namespace bsp {

template <typename T> bool parseWholeNumber(std::string_view text, T& value) {
    const char* begin = text.data();
    const char* end = begin + text.size();
    if (begin != end && *begin == '+') ++begin; // from_chars rejects a leading '+'
    const auto result = std::from_chars(begin, end, value);
    if (result.ec != std::errc() || result.ptr != end) return false;
    if constexpr (std::is_floating_point_v<T>) return std::isfinite(value);
    return true;
}

template bool parseWholeNumber<int>(std::string_view, int&);
template bool parseWholeNumber<float>(std::string_view, float&);
template bool parseWholeNumber<double>(std::string_view, double&);

Lexer::Lexer(std::string_view text, std::string name, const LexerRules& rules)
    : text_(text), name_(std::move(name)), rules_(rules) {
    using Nul = LexerRules::Nul;
    if (rules_.quoteEndsWord && rules_.quotes == LexerRules::Quotes::None) rules_.quoteEndsWord = false;
    if (rules_.nul == Nul::EndsText)
        if (const size_t nul = text_.find('\0'); nul != std::string_view::npos) text_ = text_.substr(0, nul);
    for (int byte = 0; byte < 256; ++byte) {
        const char c = char(byte);
        const bool space = isSpace(c) || (c == '\0' && rules_.nul == Nul::Space);
        const bool brace = rules_.splitBraces && (c == '{' || c == '}');
        const bool quote = c == '"' && rules_.quotes != LexerRules::Quotes::None;
        const bool endOfText = c == '\0' && rules_.nul == Nul::EndsTextOutsideComments;
        const bool endsWord = space || brace || (quote && rules_.quoteEndsWord) || endOfText;
        classes_[size_t(byte)] = uint8_t((space ? kSpace : 0) | (endsWord ? kEndsWord : 0) |
                                         (brace || quote || endOfText ? kStartsOther : 0));
    }
    if (rules_.readAhead) read();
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

void Lexer::skipSpaceAndComments() {
    const char* data = text_.data();
    const size_t size = text_.size();
    for (;;) {
        // Locals: the text's chars could alias the members, which would be stored and reloaded per char.
        size_t pos = pos_;
        int line = line_;
        while (pos < size && (classes_[uint8_t(data[pos])] & kSpace)) {
            line += data[pos] == '\n';
            ++pos;
        }
        pos_ = pos;
        line_ = line;
        if (pos + 1 >= size || data[pos] != '/') return;
        if (data[pos + 1] == '/') { // to the end of the line, whose '\n' the loop above counts
            const size_t eol = text_.find('\n', pos + 2);
            pos_ = eol == std::string_view::npos ? size : eol;
        } else if (data[pos + 1] == '*' && rules_.blockComments) {
            skipBlockComment();
        } else {
            return;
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
    const char* data = text_.data();
    const size_t size = text_.size();
    if (pos_ >= size) {
        next_.end = true;
        return;
    }
    if (classes_[uint8_t(data[pos_])] & kStartsOther) {
        if (data[pos_] == '\0') { // LexerRules::Nul::EndsTextOutsideComments
            next_.end = true;
        } else if (data[pos_] == '"') {
            readQuoted();
        } else { // a brace, split from what follows
            next_.text = std::string_view(data + pos_++, 1);
        }
        return;
    }
    // As in the engine, "//" only starts a comment at the start of a token: inside a word it is text.
    size_t end = pos_ + 1; // the first character never ends the word (it is not kStartsOther)
    while (end < size && !(classes_[uint8_t(data[end])] & kEndsWord))
        ++end;
    next_.text = std::string_view(data + pos_, end - pos_);
    pos_ = end;
}

} // namespace bsp
