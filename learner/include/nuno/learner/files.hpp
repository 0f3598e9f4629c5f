#pragma once
// Files written whole: the one way nuno replaces a file it has written before (checkpoints,
// demonstrations, datasets' JSON, CSVs, plots, the supervisor's state).

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string_view>

namespace nuno::learner {

/// Replaces `path` whole with what `write` puts into the stream: it goes to a partial file
/// beside `path`, named for this process (processes sharing a folder never write into each
/// other's), and one rename puts it in place. A reader, or a process killed midway, sees the
/// old file or the new one, never half of one; the PATH.partial-PID files of processes that
/// are no longer running (killed midway) go at the next write of `path` from any process
/// (PIDs as this process sees them). If `write` throws or the disk fills, the partial file is
/// removed, `path` is left as it was and the exception (or a std::runtime_error naming the
/// file and the fix) propagates.
void write_file_whole(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

/// The same for bytes already in memory.
void write_file_whole(const std::filesystem::path& path, std::string_view bytes);

}  // namespace nuno::learner
