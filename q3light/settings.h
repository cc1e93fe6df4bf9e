// Declarative settings, in the spirit of ericw-tools' common/settings: each option is one member object
// that carries everything about it — its spellings, worldspawn keys, default, range, group, help text and
// where its current value came from — and registers itself with the container that owns it. The command
// line parser, `q3light --help`, `q3light options --markdown` (docs/light-options.md) and the worldspawn
// reader all walk that one list.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

namespace q3l::settings {

// Where a setting's value came from, lowest priority first. Derived: a default that another option changed
// (-fast halves -bouncerays, -game picks -fs_basegame).
enum class Source : uint8_t { Default, Derived, Worldspawn, CommandLine };
std::string_view sourceName(Source source);

// What an option does in this version. NoEffect options are accepted (Radiant's build menus keep working)
// and named in a one-line note when given: debug and memory switches of q3map2 with no meaning here.
// Pending: a q3map2 option that changes the lighting, accepted but not implemented yet (warned about).
enum class Status : uint8_t { Implemented, NoEffect, Pending };

// The option table's row for one setting.
struct Declaration {
    Declaration(std::vector<std::string> names, std::vector<std::string> worldspawnKeys,
                std::string_view group, std::string_view help, std::string_view argument = "",
                Status status = Status::Implemented, std::string_view note = "")
        : names(std::move(names)), worldspawnKeys(std::move(worldspawnKeys)), group(group), help(help),
          argument(argument), status(status), note(note) {}

    std::vector<std::string> names;          // command-line spellings without dashes; the first is canonical
    std::vector<std::string> worldspawnKeys; // keys read from worldspawn when the command line did not set it
    std::string_view group;                  // help section
    std::string_view help;
    std::string_view argument; // the value's placeholder in the help ("N", "F", "F D"); empty: a flag
    Status status;
    std::string_view note; // NoEffect: why (printed when the option is given)
};

class Container;

// One setting, without its value type.
class SettingBase {
  public:
    SettingBase(Container& owner, Declaration declaration);
    virtual ~SettingBase() = default;
    SettingBase(const SettingBase&) = delete;
    SettingBase& operator=(const SettingBase&) = delete;

    const Declaration& declaration() const { return declaration_; }
    // The canonical name (the first command-line spelling, else the first worldspawn key).
    const std::string& name() const;
    Source source() const { return source_; }
    // Set by the command line or worldspawn (not a default, not a tier's default).
    bool isSet() const { return source_ >= Source::Worldspawn; }

    // Command-line arguments after the option's name: 0 for flags.
    virtual int arity() const = 0;
    // Every occurrence on the command line adds a value (-fs_basepath).
    virtual bool repeatable() const = 0;
    // Parses the value from its arguments (a worldspawn value is one string, split at spaces). Throws
    // std::invalid_argument with a message naming the option and the problem.
    virtual void parse(std::span<const std::string> args, Source source) = 0;
    virtual std::string valueText() const = 0;
    virtual std::string defaultText() const = 0;
    virtual std::string rangeText() const = 0;
    // Copies value and source from a setting of the same type and name.
    virtual void assign(const SettingBase& other) = 0;

  protected:
    [[noreturn]] void fail(const std::string& problem) const;
    Source source_ = Source::Default;

  private:
    Declaration declaration_;
};

// How a value type is parsed and printed. Specialised for the types options use.
template <typename T> struct ValueTraits;

template <typename T> class Setting final : public SettingBase {
  public:
    Setting(Container& owner, Declaration declaration, T defaultValue)
        : SettingBase(owner, std::move(declaration)), value_(defaultValue), default_(defaultValue) {}
    Setting(Container& owner, Declaration declaration, T defaultValue, T min, T max)
        : SettingBase(owner, std::move(declaration)), value_(defaultValue), default_(defaultValue), min_(min),
          max_(max) {}

    const T& value() const { return value_; }
    operator const T&() const { return value_; }
    const T& defaultValue() const { return default_; }
    // Code that sets a value (tests, tools) sets it as the command line would.
    Setting& operator=(const T& value) {
        set(value, Source::CommandLine);
        return *this;
    }
    void set(const T& value, Source source) {
        value_ = value;
        source_ = source;
    }
    // A default that follows from another option (-fast): only where nothing set the value.
    void setDerivedDefault(const T& value) {
        if (isSet()) return;
        value_ = value;
        source_ = Source::Derived;
    }

    int arity() const override { return ValueTraits<T>::arity; }
    bool repeatable() const override { return ValueTraits<T>::repeatable; }
    void parse(std::span<const std::string> args, Source source) override {
        // Worldspawn numbers read as the engine's atof does: a leading number, the rest ignored.
        std::optional<T> parsed = ValueTraits<T>::parse(args, source == Source::Worldspawn);
        if (!parsed) fail("'" + joined(args) + "' is not " + std::string(ValueTraits<T>::expected));
        if (min_ && max_ && !ValueTraits<T>::within(*parsed, *min_, *max_))
            fail("'" + joined(args) + "' is outside " + rangeText());
        set(*parsed, source);
    }
    std::string valueText() const override { return ValueTraits<T>::format(value_); }
    std::string defaultText() const override { return ValueTraits<T>::format(default_); }
    std::string rangeText() const override {
        return min_ && max_ ? ValueTraits<T>::format(*min_) + " to " + ValueTraits<T>::format(*max_) : "";
    }
    void assign(const SettingBase& other) override {
        const auto& o = static_cast<const Setting&>(other);
        value_ = o.value_;
        source_ = o.source_;
    }

  private:
    static std::string joined(std::span<const std::string> args) {
        std::string out;
        for (const std::string& a : args)
            out += (out.empty() ? "" : " ") + a;
        return out;
    }
    T value_;
    T default_;
    std::optional<T> min_, max_;
};

// Owns the registration list of its settings (members of the derived class, in declaration order).
// Copying copies every value and source into the copy's own settings.
class Container {
  public:
    Container() = default;
    Container(const Container&) = delete;
    Container& operator=(const Container&) = delete;

    std::span<SettingBase* const> all() const { return settings_; }
    // By any command-line spelling (without dashes), case-insensitive; nullptr when none.
    SettingBase* find(std::string_view name) const;

  protected:
    void assignAll(const Container& other);

  private:
    friend class SettingBase;
    std::vector<SettingBase*> settings_;
};

// Sets every setting with worldspawn keys that the command line did not set from the first of its keys
// that `lookup` finds (lookup(key) gives the value or nullptr). A value that does not parse is returned as
// a message (naming `where`, the key and the problem) and leaves the setting as it was.
template <typename Lookup>
std::vector<std::string> applyWorldspawn(Container& container, Lookup&& lookup, const std::string& where);

// ---- value types ----

template <> struct ValueTraits<bool> {
    static constexpr int arity = 0;
    static constexpr bool repeatable = false;
    static constexpr std::string_view expected = "a flag";
    static std::optional<bool> parse(std::span<const std::string> args, bool lenient); // worldspawn "0"/"1"
    static std::string format(bool v) { return v ? "on" : "off"; }
    static bool within(bool, bool, bool) { return true; }
};
template <> struct ValueTraits<int> {
    static constexpr int arity = 1;
    static constexpr bool repeatable = false;
    static constexpr std::string_view expected = "an integer";
    static std::optional<int> parse(std::span<const std::string> args, bool lenient);
    static std::string format(int v) { return std::to_string(v); }
    static bool within(int v, int lo, int hi) { return v >= lo && v <= hi; }
};
template <> struct ValueTraits<float> {
    static constexpr int arity = 1;
    static constexpr bool repeatable = false;
    static constexpr std::string_view expected = "a finite number";
    static std::optional<float> parse(std::span<const std::string> args, bool lenient);
    static std::string format(float v);
    static bool within(float v, float lo, float hi) { return v >= lo && v <= hi; }
};
template <> struct ValueTraits<std::string> {
    static constexpr int arity = 1;
    static constexpr bool repeatable = false;
    static constexpr std::string_view expected = "a word";
    static std::optional<std::string> parse(std::span<const std::string> args, bool lenient);
    static std::string format(const std::string& v) { return v.empty() ? "none" : v; }
    static bool within(const std::string&, const std::string&, const std::string&) { return true; }
};
// Repeatable options (-fs_basepath): each occurrence adds one value.
template <> struct ValueTraits<std::vector<std::string>> {
    static constexpr int arity = 1;
    static constexpr bool repeatable = true;
    static constexpr std::string_view expected = "a path";
    static std::optional<std::vector<std::string>> parse(std::span<const std::string> args, bool lenient);
    static std::string format(const std::vector<std::string>& v);
    static bool within(const std::vector<std::string>&, const std::vector<std::string>&,
                       const std::vector<std::string>&) {
        return true;
    }
};
// Two numbers on the command line (-backsplash F D).
template <> struct ValueTraits<std::array<float, 2>> {
    static constexpr int arity = 2;
    static constexpr bool repeatable = false;
    static constexpr std::string_view expected = "two finite numbers";
    static std::optional<std::array<float, 2>> parse(std::span<const std::string> args, bool lenient);
    static std::string format(const std::array<float, 2>& v);
    static bool within(const std::array<float, 2>&, const std::array<float, 2>&,
                       const std::array<float, 2>&) {
        return true;
    }
};
// Three numbers in one worldspawn value ("64 64 128"), each within the range's components.
template <> struct ValueTraits<glm::vec3> {
    static constexpr int arity = 3;
    static constexpr bool repeatable = false;
    static constexpr std::string_view expected = "three finite numbers";
    static std::optional<glm::vec3> parse(std::span<const std::string> args, bool lenient);
    static std::string format(const glm::vec3& v);
    static bool within(const glm::vec3& v, const glm::vec3& lo, const glm::vec3& hi);
};
// Five numbers in one worldspawn value (_floodlight "r g b distance intensity").
template <> struct ValueTraits<std::array<float, 5>> {
    static constexpr int arity = 5;
    static constexpr bool repeatable = false;
    static constexpr std::string_view expected = "five finite numbers";
    static std::optional<std::array<float, 5>> parse(std::span<const std::string> args, bool lenient);
    static std::string format(const std::array<float, 5>& v);
    static bool within(const std::array<float, 5>& v, const std::array<float, 5>& lo,
                       const std::array<float, 5>& hi);
};

// Splits a worldspawn value at whitespace.
std::vector<std::string> splitWords(std::string_view text);

// ---- template implementation ----

template <typename Lookup>
std::vector<std::string> applyWorldspawn(Container& container, Lookup&& lookup, const std::string& where) {
    std::vector<std::string> problems;
    for (SettingBase* s : container.all()) {
        if (s->source() == Source::CommandLine) continue;
        for (const std::string& key : s->declaration().worldspawnKeys) {
            const std::string* value = lookup(key);
            if (!value) continue;
            std::vector<std::string> words = splitWords(*value);
            if (s->arity() == 1 && words.size() > 1) words = {*value};
            try {
                s->parse(words, Source::Worldspawn);
            } catch (const std::invalid_argument& e) {
                problems.push_back(where + ": worldspawn " + key + ": " + e.what() + "; using " +
                                   s->valueText());
            }
            break;
        }
    }
    return problems;
}

} // namespace q3l::settings
