#include "bsp/filesystem.h"

#include <fnmatch.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <unordered_map>

#include <zip.h>

#include "bsp/error.h"
#include "bsp/text.h"

namespace bsp {

namespace fs = std::filesystem;

namespace {

// Larger members than this are refused rather than read (the largest real BSP is ~20 MB).
constexpr uint64_t kMaxMemberBytes = uint64_t(1) << 28;
// Reading grows the buffer by what actually decompresses, at most this much ahead of it: a corrupt or
// hostile directory entry that claims a huge size costs nothing until the data is really there.
constexpr size_t kReadChunk = size_t(1) << 20;

bool endsWith(std::string_view text, std::string_view suffix) {
    return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

struct ZipCloser {
    void operator()(zip_t* archive) const { zip_discard(archive); }
};

std::string zipErrorText(int code) {
    zip_error_t error;
    zip_error_init_with_code(&error, code);
    std::string text = zip_error_strerror(&error);
    zip_error_fini(&error);
    return text;
}

// One place files come from: a pk3 archive or a plain game folder. Both are indexed by normalised name.
struct Source {
    std::string path; // the pk3 file or the folder
    bool isPk3 = false;
    std::unique_ptr<zip_t, ZipCloser> archive;
    std::unordered_map<std::string, zip_uint64_t> members;   // normalised name → archive index
    std::unordered_map<std::string, std::string> looseFiles; // normalised name → path relative to `path`
    mutable std::mutex archiveMutex; // a libzip archive must not be read from two threads at once

    bool contains(const std::string& key) const {
        return isPk3 ? members.count(key) != 0 : looseFiles.count(key) != 0;
    }

    template <typename Visit> void forEachName(Visit&& visit) const {
        if (isPk3) {
            for (const auto& entry : members)
                visit(entry.first);
        } else {
            for (const auto& entry : looseFiles)
                visit(entry.first);
        }
    }
};

std::unique_ptr<Source> openPk3(const fs::path& file) {
    auto source = std::make_unique<Source>();
    source->path = file.string();
    source->isPk3 = true;
    int errorCode = 0;
    source->archive.reset(zip_open(source->path.c_str(), ZIP_RDONLY, &errorCode));
    if (!source->archive)
        throw FormatError(source->path, "cannot open as a pk3 (zip) archive: " + zipErrorText(errorCode));
    const zip_int64_t count = zip_get_num_entries(source->archive.get(), 0);
    for (zip_int64_t i = 0; i < count; ++i) {
        const char* name = zip_get_name(source->archive.get(), zip_uint64_t(i), ZIP_FL_ENC_RAW);
        if (!name) continue;
        const std::string key = normalizeVirtualPath(name);
        if (key.empty() || key.back() == '/') continue; // folder entries
        source->members.try_emplace(key, zip_uint64_t(i));
    }
    return source;
}

std::unique_ptr<Source> indexFolder(const fs::path& folder) {
    auto source = std::make_unique<Source>();
    source->path = folder.string();
    std::error_code ec;
    for (auto it =
             fs::recursive_directory_iterator(folder, fs::directory_options::skip_permission_denied, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        std::error_code typeError;
        if (!it->is_regular_file(typeError)) continue;
        const std::string relative = it->path().lexically_relative(folder).generic_string();
        source->looseFiles.try_emplace(normalizeVirtualPath(relative), relative);
    }
    return source;
}

// The entry's bytes, or its first `limit` bytes (then `size` gets the whole entry's size).
std::vector<uint8_t> readMember(const Source& source, const std::string& key, size_t limit = SIZE_MAX,
                                uint64_t* size = nullptr) {
    const zip_uint64_t index = source.members.at(key);
    const std::string where = source.path + ":" + key;
    std::lock_guard lock(source.archiveMutex);
    zip_stat_t stat;
    zip_stat_init(&stat);
    if (zip_stat_index(source.archive.get(), index, 0, &stat) != 0 || !(stat.valid & ZIP_STAT_SIZE))
        throw FormatError(where, "cannot read the archive entry's size");
    if (stat.size > kMaxMemberBytes)
        throw FormatError(where, "archive entry of " + std::to_string(stat.size) + " bytes is too large");
    std::unique_ptr<zip_file_t, int (*)(zip_file_t*)> file(zip_fopen_index(source.archive.get(), index, 0),
                                                           zip_fclose);
    if (!file)
        throw FormatError(where, std::string("cannot open the archive entry: ") +
                                     zip_strerror(source.archive.get()));
    if (size) *size = stat.size;
    const size_t expected = std::min(size_t(stat.size), limit);
    std::vector<uint8_t> bytes;
    size_t done = 0;
    while (done < expected) {
        bytes.resize(std::min(expected, done + kReadChunk));
        const zip_int64_t n = zip_fread(file.get(), bytes.data() + done, bytes.size() - done);
        if (n < 0)
            throw FormatError(where, std::string("corrupt archive entry: ") + zip_file_strerror(file.get()));
        if (n == 0) break;
        done += size_t(n);
    }
    if (done != expected) throw FormatError(where, "archive entry is shorter than its recorded size");
    return bytes;
}

std::vector<uint8_t> readLoose(const Source& source, const std::string& key, size_t limit = SIZE_MAX,
                               uint64_t* size = nullptr) {
    const fs::path path = fs::path(source.path) / source.looseFiles.at(key);
    std::error_code ec;
    const uintmax_t fileSize = fs::file_size(path, ec);
    if (!ec && fileSize > kMaxMemberBytes)
        throw FormatError(path.string(), "file of " + std::to_string(fileSize) + " bytes is too large");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(path.string(), std::string("cannot open: ") + std::strerror(errno));
    std::vector<uint8_t> bytes;
    if (limit == SIZE_MAX) {
        bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    } else {
        bytes.resize(limit);
        in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(limit));
        bytes.resize(size_t(in.gcount())); // a shorter file sets eof, not bad
    }
    if (in.bad()) throw FormatError(path.string(), "read error");
    if (size) *size = ec ? bytes.size() : uint64_t(fileSize);
    return bytes;
}

} // namespace

struct FileSystem::Impl {
    std::vector<std::string> searchFolders;
    std::vector<std::unique_ptr<Source>> sources; // in priority order: the first that has a name wins

    const Source* find(const std::string& key) const {
        for (const auto& source : sources)
            if (source->contains(key)) return source.get();
        return nullptr;
    }
};

std::string normalizeVirtualPath(const std::string& path) {
    std::string out = toLower(path);
    std::replace(out.begin(), out.end(), '\\', '/');
    for (;;) {
        if (out.starts_with("./")) {
            out.erase(0, 2);
        } else if (out.starts_with("/")) {
            out.erase(0, 1);
        } else {
            break;
        }
    }
    return out;
}

FileSystem::FileSystem(const FileSystemOptions& options, const std::vector<std::string>& forbiddenPatterns)
    : impl_(std::make_unique<Impl>()) {
    std::vector<std::string> games;
    if (!options.game.empty() && options.game != options.baseGame) games.push_back(options.game);
    games.push_back(options.baseGame);

    const auto forbidden = [&](const std::string& name) {
        return std::any_of(forbiddenPatterns.begin(), forbiddenPatterns.end(), [&](const std::string& p) {
            return fnmatch(p.c_str(), name.c_str(), FNM_CASEFOLD) == 0;
        });
    };
    for (const std::string& basePath : options.basePaths) {
        for (const std::string& game : games) {
            std::error_code ec;
            const fs::path folder = fs::absolute(fs::path(basePath) / game, ec).lexically_normal();
            if (ec || !fs::is_directory(folder, ec) || forbidden(game)) continue;
            impl_->searchFolders.push_back(folder.string());

            // Plain files first, then the pk3s, the name that sorts last first.
            impl_->sources.push_back(indexFolder(folder));
            std::vector<fs::path> pk3s;
            for (const auto& entry : fs::directory_iterator(folder, ec)) {
                std::error_code typeError;
                if (entry.is_regular_file(typeError) &&
                    toLower(entry.path().extension().string()) == ".pk3" &&
                    !forbidden(entry.path().filename().string()))
                    pk3s.push_back(entry.path());
            }
            std::sort(pk3s.begin(), pk3s.end(), [](const fs::path& a, const fs::path& b) {
                return toLower(a.filename().string()) > toLower(b.filename().string());
            });
            for (const fs::path& pk3 : pk3s)
                impl_->sources.push_back(openPk3(pk3));
        }
    }
}

FileSystem::~FileSystem() = default;
FileSystem::FileSystem(FileSystem&&) noexcept = default;
FileSystem& FileSystem::operator=(FileSystem&&) noexcept = default;

std::optional<std::vector<uint8_t>> FileSystem::read(const std::string& virtualPath) const {
    const std::string key = normalizeVirtualPath(virtualPath);
    const Source* source = impl_->find(key);
    if (!source) return std::nullopt;
    return source->isPk3 ? readMember(*source, key) : readLoose(*source, key);
}

std::optional<FilePrefix> FileSystem::readPrefix(const std::string& virtualPath, size_t maxBytes) const {
    const std::string key = normalizeVirtualPath(virtualPath);
    const Source* source = impl_->find(key);
    if (!source) return std::nullopt;
    FilePrefix prefix;
    prefix.bytes = source->isPk3 ? readMember(*source, key, maxBytes, &prefix.size)
                                 : readLoose(*source, key, maxBytes, &prefix.size);
    return prefix;
}

bool FileSystem::exists(const std::string& virtualPath) const {
    return impl_->find(normalizeVirtualPath(virtualPath)) != nullptr;
}

std::vector<std::string> FileSystem::list(const std::string& folder, const std::string& extension) const {
    std::string prefix = normalizeVirtualPath(folder);
    while (!prefix.empty() && prefix.back() == '/')
        prefix.pop_back();
    if (!prefix.empty()) prefix += '/';
    const std::string suffix = toLower(extension);
    std::vector<std::string> names;
    for (const auto& source : impl_->sources) {
        source->forEachName([&](const std::string& name) {
            // Direct children only, as the engine's file listing.
            if (name.size() > prefix.size() && name.starts_with(prefix) && endsWith(name, suffix) &&
                name.find('/', prefix.size()) == std::string::npos)
                names.push_back(name);
        });
    }
    std::sort(names.begin(), names.end());
    names.erase(std::unique(names.begin(), names.end()), names.end());
    return names;
}

std::string FileSystem::describe(const std::string& virtualPath) const {
    const std::string key = normalizeVirtualPath(virtualPath);
    const Source* source = impl_->find(key);
    if (!source) return virtualPath;
    if (source->isPk3) {
        std::lock_guard lock(source->archiveMutex);
        const char* stored = zip_get_name(source->archive.get(), source->members.at(key), ZIP_FL_ENC_RAW);
        return source->path + ":" + (stored ? stored : key);
    }
    return (fs::path(source->path) / source->looseFiles.at(key)).string();
}

const std::vector<std::string>& FileSystem::searchFolders() const {
    return impl_->searchFolders;
}

} // namespace bsp
