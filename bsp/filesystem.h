// The game's virtual file system: pk3 (zip) archives and plain folders, searched like the engine does.
//
// Search order (first match wins): for each game folder, last the base game and first the mod
// (`-fs_game`), plain files in the folder beat pk3 contents, and among pk3s the one whose name sorts
// last wins. Lookups are case-insensitive and use '/' separators.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace bsp {

struct FileSystemOptions {
    std::vector<std::string> basePaths; // -fs_basepath (may be several); each holds game folders
    std::string baseGame = "baseq3";    // -fs_basegame (OpenArena: baseoa)
    std::string game;                   // -fs_game: a mod folder searched before baseGame; empty: none
};

struct FilePrefix {
    std::vector<uint8_t> bytes;
    uint64_t size = 0; // of the whole file
};

class FileSystem {
  public:
    // Opens every pk3 under each <basePath>/<game folder>. An unreadable pk3 throws FormatError naming it.
    // `forbidden` (-fs_forbiddenpath): pk3s and game folders whose name matches one of these shell patterns
    // ("pak?.pk3", case-insensitive) are not read.
    explicit FileSystem(const FileSystemOptions& options, const std::vector<std::string>& forbidden = {});
    ~FileSystem();
    FileSystem(FileSystem&&) noexcept;
    FileSystem& operator=(FileSystem&&) noexcept;

    // The bytes of a virtual path ("scripts/base.shader"), or nullopt when no source has it.
    std::optional<std::vector<uint8_t>> read(const std::string& virtualPath) const;
    // Its first `maxBytes` bytes (all of it when shorter) and its whole size: a header without
    // inflating the rest of a compressed pk3 entry.
    std::optional<FilePrefix> readPrefix(const std::string& virtualPath, size_t maxBytes) const;
    bool exists(const std::string& virtualPath) const;
    // Virtual paths under `folder` ending in `extension` (e.g. "scripts", ".shader"), sorted, unique.
    std::vector<std::string> list(const std::string& folder, const std::string& extension) const;
    // Where a virtual path was found ("/path/pak0.pk3:maps/x.bsp" or a plain path), for messages.
    std::string describe(const std::string& virtualPath) const;

    // Game folders actually searched, in priority order, as absolute paths.
    const std::vector<std::string>& searchFolders() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Normalises a virtual path: lower case, '\\' to '/', no leading "./" or '/'.
std::string normalizeVirtualPath(const std::string& path);

} // namespace bsp
