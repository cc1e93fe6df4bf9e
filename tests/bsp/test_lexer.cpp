// bsp::Lexer, the one tokenizer of the text formats: each rule of LexerRules on the inputs where the
// formats differ, line numbers, errors, and the whole-token number parser.
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bsp/error.h"
#include "bsp/lexer.h"

namespace {

using bsp::Lexer;
using bsp::LexerRules;
using Nul = LexerRules::Nul;
using Quotes = LexerRules::Quotes;

// The tokens of `text` as "text@line", quoted ones as "\"text\"@line".
std::vector<std::string> tokens(std::string_view text, const LexerRules& rules) {
    Lexer lexer(text, "test.txt", rules);
    std::vector<std::string> out;
    while (!lexer.peek().end) {
        const bsp::Token token = lexer.take();
        const std::string body(token.text);
        out.push_back((token.quoted ? "\"" + body + "\"" : body) + "@" + std::to_string(token.line));
    }
    return out;
}

std::string errorOf(std::string_view text, const LexerRules& rules) {
    try {
        tokens(text, rules);
    } catch (const bsp::FormatError& e) {
        return e.what();
    }
    return "";
}

using List = std::vector<std::string>;

// parseWholeNumber as an optional, for comparisons.
template <typename T> std::optional<T> whole(std::string_view text) {
    T value;
    if (bsp::parseWholeNumber(text, value)) return value;
    return std::nullopt;
}

TEST(Lexer, WordsSplitAtWhitespaceAndLinesCount) {
    EXPECT_EQ(tokens("a\tb\r\n c\f\v\n\nd", {}), (List{"a@1", "b@1", "c@2", "d@4"}));
    EXPECT_EQ(tokens("", {}), List{});
    EXPECT_EQ(tokens(" \n ", {}), List{});
}

TEST(Lexer, BracesSplitFromWordsOnlyWhenAsked) {
    EXPECT_EQ(tokens("{map}x", {.splitBraces = true}), (List{"{@1", "map@1", "}@1", "x@1"}));
    EXPECT_EQ(tokens("{map}x", {}), (List{"{map}x@1"}));
}

TEST(Lexer, LineCommentsOnlyAtTheStartOfAToken) {
    EXPECT_EQ(tokens("a // b c\nd", {}), (List{"a@1", "d@2"}));
    EXPECT_EQ(tokens("a//b c", {}), (List{"a//b@1", "c@1"}));
    EXPECT_EQ(tokens("a //", {}), (List{"a@1"}));
    EXPECT_EQ(tokens("a /", {}), (List{"a@1", "/@1"}));
}

TEST(Lexer, BlockCommentsWhenAsked) {
    const LexerRules rules{.blockComments = true};
    EXPECT_EQ(tokens("a /* x\ny */ b", rules), (List{"a@1", "b@2"}));
    EXPECT_EQ(tokens("a/*x*/ b", rules), (List{"a/*x*/@1", "b@1"})); // inside a word it is text
    EXPECT_EQ(tokens("a /* x */", {}), (List{"a@1", "/*@1", "x@1", "*/@1"}));
}

TEST(Lexer, AnUnclosedBlockCommentRunsToTheEndAndIsReported) {
    Lexer lexer("a\n/* never\nclosed\nb", "test.txt", {.blockComments = true});
    EXPECT_EQ(lexer.take().text, "a");
    EXPECT_EQ(lexer.unterminatedCommentLine(), 0);
    EXPECT_TRUE(lexer.take().end);
    EXPECT_EQ(lexer.unterminatedCommentLine(), 2);
}

TEST(Lexer, QuotesToTheQuoteSpanLinesAndMustClose) {
    const LexerRules rules{.quotes = Quotes::ToQuote};
    EXPECT_EQ(tokens("\"a b\nc\" d \"\"", rules), (List{"\"a b\nc\"@1", "d@2", "\"\"@2"}));
    EXPECT_EQ(tokens("ab\"cd\"", rules), (List{"ab\"cd\"@1"})); // a quote inside a word is text
    EXPECT_EQ(errorOf("x\n\n\"open\nend", rules), "test.txt: line 3: unterminated quoted string");
}

TEST(Lexer, AQuoteCanEndAWord) {
    const LexerRules rules{.quotes = Quotes::ToQuote, .quoteEndsWord = true};
    EXPECT_EQ(tokens("ab\"cd\"ef", rules), (List{"ab@1", "\"cd\"@1", "ef@1"}));
}

TEST(Lexer, QuotesToTheQuoteOrTheLineEnd) {
    const LexerRules rules{.quotes = Quotes::ToQuoteOrLineEnd};
    EXPECT_EQ(tokens("\"a b\" \"open\nc", rules), (List{"\"a b\"@1", "\"open\"@1", "c@2"}));
    EXPECT_EQ(tokens("\"open", rules), (List{"\"open\"@1"}));
}

TEST(Lexer, WithoutQuotesAQuoteIsText) {
    EXPECT_EQ(tokens("\"a b\"", {}), (List{"\"a@1", "b\"@1"}));
}

TEST(Lexer, QuotedTokensAreNeverBracesOrNumbers) {
    Lexer lexer("\"{\" \"1\" { 1", "test.txt", {.splitBraces = true, .quotes = Quotes::ToQuote});
    const bsp::Token brace = lexer.take();
    const bsp::Token one = lexer.take();
    EXPECT_TRUE(brace.quoted && !brace.is("{") && !brace.isBrace());
    int value = 0;
    EXPECT_FALSE(one.number(value));
    EXPECT_TRUE(lexer.take().isBrace());
    EXPECT_TRUE(lexer.take().number(value));
    EXPECT_EQ(value, 1);
}

// The four meanings of a NUL byte, on one text with NULs in a word, between words and in a comment.
TEST(Lexer, WhatANulMeans) {
    using namespace std::string_view_literals;
    const std::string_view text = "a\0b c // \0 x\nd\0e"sv;
    EXPECT_EQ(tokens(text, {.nul = Nul::Ordinary}),
              (List{std::string("a\0b@1", 5), "c@1", std::string("d\0e@2", 5)}));
    EXPECT_EQ(tokens(text, {.nul = Nul::Space}), (List{"a@1", "b@1", "c@1", "d@2", "e@2"}));
    EXPECT_EQ(tokens(text, {.nul = Nul::EndsText}), (List{"a@1"}));
    EXPECT_EQ(tokens("a // \0 x\nb\0c"sv, {.nul = Nul::EndsText}), (List{"a@1"}));
    EXPECT_EQ(tokens("a // \0 x\nb\0c"sv, {.nul = Nul::EndsTextOutsideComments}), (List{"a@1", "b@2"}));
    EXPECT_EQ(tokens("\"a\0b\""sv, {.quotes = Quotes::ToQuote, .nul = Nul::Ordinary}),
              (List{std::string("\"a\0b\"@1", 7)}));
    EXPECT_EQ(errorOf("\"a\0b\""sv, {.quotes = Quotes::ToQuote, .nul = Nul::EndsText}),
              "test.txt: line 1: unterminated quoted string");
}

// Read-ahead decides whether an error in the next token is thrown when the one before it is taken.
TEST(Lexer, ReadAheadThrowsTheNextTokensErrorOnTake) {
    const std::string_view text = "x \"open";
    Lexer lazy(text, "test.txt", {.quotes = Quotes::ToQuote});
    EXPECT_EQ(lazy.take().text, "x");
    EXPECT_THROW(lazy.peek(), bsp::FormatError);

    Lexer ahead(text, "test.txt", {.quotes = Quotes::ToQuote, .readAhead = true});
    EXPECT_EQ(ahead.peek().text, "x");
    EXPECT_THROW(ahead.take(), bsp::FormatError);

    EXPECT_THROW(Lexer("\"open", "test.txt", {.quotes = Quotes::ToQuote, .readAhead = true}),
                 bsp::FormatError);
    EXPECT_NO_THROW(Lexer("\"open", "test.txt", {.quotes = Quotes::ToQuote}));
}

TEST(Lexer, EndRepeatsAndHasTheLastLine) {
    Lexer lexer("a\n\n", "test.txt", {});
    lexer.take();
    EXPECT_TRUE(lexer.take().end);
    const bsp::Token end = lexer.take();
    EXPECT_TRUE(end.end);
    EXPECT_EQ(end.line, 3);
    EXPECT_FALSE(end.is(""));
}

TEST(Lexer, ExpectAndFailNameTheFileAndLine) {
    Lexer lexer("( x\n", "maps/a.map", {});
    EXPECT_EQ(lexer.expect("(").line, 1);
    try {
        lexer.expect(")");
        FAIL() << "no error";
    } catch (const bsp::FormatError& e) {
        EXPECT_STREQ(e.what(), "maps/a.map: line 1: expected ')', found \"x\"");
        EXPECT_EQ(e.file(), "maps/a.map");
    }
    try {
        lexer.expect(")");
        FAIL() << "no error";
    } catch (const bsp::FormatError& e) {
        EXPECT_STREQ(e.what(), "maps/a.map: line 2: expected ')', found end of file");
    }
    EXPECT_THROW(lexer.fail(7, "problem"), bsp::FormatError);
}

TEST(Lexer, DescribeCutsLongTokens) {
    const std::string longWord(100, 'w');
    Lexer lexer(longWord, "test.txt", {});
    EXPECT_EQ(Lexer::describe(lexer.take()), "\"" + std::string(64, 'w') + "\"… (100 bytes)");
    EXPECT_EQ(Lexer::describe(lexer.take()), "end of file");
}

TEST(Lexer, WholeNumbers) {
    EXPECT_EQ(whole<double>("+1.5"), 1.5);
    EXPECT_EQ(whole<double>("-2e3"), -2000.0);
    EXPECT_EQ(whole<double>("1e39"), 1e39);
    EXPECT_EQ(whole<float>("1e39"), std::nullopt); // beyond float
    EXPECT_EQ(whole<double>("1e309"), std::nullopt);
    EXPECT_EQ(whole<double>("nan"), std::nullopt);
    EXPECT_EQ(whole<float>("inf"), std::nullopt);
    EXPECT_EQ(whole<double>("1.5x"), std::nullopt);
    EXPECT_EQ(whole<double>(""), std::nullopt);
    EXPECT_EQ(whole<double>("+"), std::nullopt);
    EXPECT_EQ(whole<double>("0x10"), std::nullopt);
    EXPECT_EQ(whole<int>("12"), 12);
    EXPECT_EQ(whole<int>("+12"), 12);
    EXPECT_EQ(whole<int>("1.5"), std::nullopt);
    EXPECT_EQ(whole<int>("2147483648"), std::nullopt);
    // One '+' is skipped and the rest read as from_chars reads it: the parsers have always taken "+-1".
    EXPECT_EQ(whole<int>("+-1"), -1);
    EXPECT_EQ(whole<int>("++1"), std::nullopt);
}

} // namespace
