// Report files: atomic JSON/text writes, JSON reads and output directories, with failures
// reported as InputError naming the path (exit code 2 of INTERFACE.md).
#pragma once
#include <nlohmann/json.hpp>
#include <initializer_list>
#include <string>

#include "atomic_file.hpp"  // write_text_atomic

namespace slosh {

/// write_text_atomic of j.dump(indent) plus a final newline. Non-finite numbers are
/// written as null (nlohmann's behaviour).
void write_json_atomic(const std::string& path, const nlohmann::json& j, int indent = 1);

/// Reads and parses a JSON file. Throws InputError "PATH: ..." when the file cannot be
/// read or is not valid JSON.
nlohmann::json read_json_file(const std::string& path);

/// Creates `path` (and its parents) if needed and checks that a file can be created in
/// it (a probe file, removed again). Throws InputError "--out PATH: cannot create/write
/// ..." otherwise.
void ensure_directory(const std::string& path);

/// Refuses (InputError) before a run, rather than after it, the report files of folder `dir`
/// that could not be replaced: a name among `files` taken by a directory or another
/// non-regular file.
void check_report_files(const std::string& dir, std::initializer_list<const char*> files);

}  // namespace slosh
