// The one tokenizer of the text formats (entity lump, .map, .srf, shader scripts). The formats agree on
// whitespace (bsp::isSpace), on "//" comments at the start of a token and on counting lines; they differ
// in braces, quotes, block comments and NUL bytes, which each parser states in a LexerRules.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace bsp {

struct LexerRules {
    // '{' and '}' are tokens of their own even when glued to a word ("{map" reads as "{" "map");
    // otherwise they are ordinary characters and a brace is a word like any other.
    bool splitBraces = false;

    enum class Quotes {
        None,             // '"' is an ordinary character
        ToQuote,          // a '"' at the start of a token runs to the next '"', across lines; none: error
        ToQuoteOrLineEnd, // ... to the next '"' or to the end of the line (the engine's COM_Parse)
    };
    Quotes quotes = Quotes::None;
    // A '"' also ends a word (ab"cd" reads as ab, then "cd"). Only with quotes.
    bool quoteEndsWord = false;

    // "/*" at the start of a token starts a comment up to "*/"; one never closed runs to the end of the
    // text and is reported by Lexer::unterminatedCommentLine, not thrown.
    bool blockComments = false;

    enum class Nul {
        Ordinary,                // part of a word
        Space,                   // whitespace
        EndsText,                // the text ends at the first NUL, wherever it is (a C string)
        EndsTextOutsideComments, // ends a word, and the text where a token would start; comments read on
    };
    Nul nul = Nul::Ordinary;

    // The next token is read as soon as one is taken (and on construction), so an error in it (an
    // unterminated quote) is thrown then; otherwise it is read when the parser first looks at it.
    bool readAhead = false;
};

// Reads the whole text as a finite number of type T (int, float or double): one optional leading '+',
// then what std::from_chars reads, up to the end. False when it is not one ("nan", "inf", values beyond
// T's range, anything after the number); `value` is then unspecified. (Not a std::optional: GCC builds
// an optional<double> result in memory and reads it back at once, a store-forwarding stall that cost
// .map parsing some 15% of its time.)
template <typename T> bool parseWholeNumber(std::string_view text, T& value);

struct Token {
    std::string_view text; // without the quotes
    int line = 0;          // 1-based line where the token starts
    bool quoted = false;   // written in quotes: never a keyword, brace or number
    bool end = false;      // past the last token
    bool is(std::string_view s) const { return !end && !quoted && text == s; }
    bool isBrace() const { return is("{") || is("}"); }
    // Reads the token as a whole finite number (parseWholeNumber); false when it is quoted or the end.
    template <typename T> bool number(T& value) const {
        return !end && !quoted && parseWholeNumber(text, value);
    }
};

// Tokens of one text with one token of look-ahead. Errors are bsp::FormatError("NAME: line N: problem").
class Lexer {
  public:
    // `text` must outlive the lexer and its tokens; `name` is the file that error messages name.
    Lexer(std::string_view text, std::string name, const LexerRules& rules);

    const Token& peek() {
        if (!hasNext_) read();
        return next_;
    }
    Token take() {
        const Token token = peek();
        hasNext_ = false;
        if (rules_.readAhead) read();
        return token;
    }
    // Takes the next token, which must be the unquoted word `what`.
    Token expect(std::string_view what);

    [[noreturn]] void fail(int line, const std::string& problem) const;

    // A token as error messages quote it ("end of file", or the text in quotes, long ones cut).
    static std::string describe(const Token& token);

    // The line of a /* comment that was never closed, or 0 (LexerRules::blockComments).
    int unterminatedCommentLine() const { return unterminatedCommentLine_; }

  private:
    // Bits of classes_: what a byte is under the rules (looked up per character: the hot loop of a .map).
    static constexpr uint8_t kSpace = 1;       // whitespace
    static constexpr uint8_t kEndsWord = 2;    // ends an unquoted word (whitespace included)
    static constexpr uint8_t kStartsOther = 4; // at a token's start: a brace, a quote or the end, no word

    void skipSpaceAndComments();
    void skipBlockComment();
    void readQuoted();
    void read();

    std::string_view text_;
    std::string name_;
    LexerRules rules_;
    std::array<uint8_t, 256> classes_{};
    size_t pos_ = 0;
    int line_ = 1;
    int unterminatedCommentLine_ = 0;
    Token next_;
    bool hasNext_ = false;
};

} // namespace bsp
