/// @file fuzz_plant_common.hpp
/// Shared part of the plant-reader harnesses (header-only): a private scratch folder in RAM with
/// the shipped vessel files (so a scenario's `vessel = "../vessels/shuttle_tanker.toml"`
/// resolves, as it does from config/scenarios; copied without their comment lines and blank
/// lines, the same TOML data at half the size, because every scenario input parses its vessel
/// again), the input written to a file there (the plant's
/// readers take paths), and the exception check: the readers may throw hfplant::Error only, with
/// a message that starts with the file's path; any other exception is a defect.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include "hfplant/error.hpp"

namespace fuzzplant
{

inline std::string &scratch()
{
    static std::string dir;
    return dir;
}

/// Make the scratch folder (once): <tmp>/hf-fuzz-XXXXXX/{vessels,scenarios}.
inline void setup()
{
    const char *base = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    std::string tmpl = std::string(base) + "/hf-fuzz-XXXXXX";
    if (mkdtemp(&tmpl[0]) == nullptr) {
        std::perror("mkdtemp");
        std::abort();
    }
    scratch() = tmpl;
    mkdir((tmpl + "/vessels").c_str(), 0700);
    mkdir((tmpl + "/scenarios").c_str(), 0700);
    for (const char *v : {"shuttle_tanker.toml", "rov_ukwial.toml"}) {
        std::ifstream in(std::string(HF_SOURCE_DIR) + "/config/vessels/" + v, std::ios::binary);
        std::ofstream out(tmpl + "/vessels/" + v, std::ios::binary);
        std::string line;
        std::size_t kept = 0;
        while (std::getline(in, line)) {
            const std::size_t a = line.find_first_not_of(" \t\r");
            if (a != std::string::npos && line[a] != '#') {
                out << line << '\n';
                ++kept;
            }
        }
        if (!in.eof() || !out || kept == 0U) {
            std::fprintf(stderr, "fuzz: cannot copy %s\n", v);
            std::abort();
        }
    }
}

/// Write the input to <scratch>/<rel> and return the path.
inline std::string put(const char *rel, const uint8_t *data, size_t size)
{
    const std::string path = scratch() + "/" + rel;
    FILE *f = std::fopen(path.c_str(), "wb");
    if (f == nullptr || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) {
        std::perror(path.c_str());
        std::abort();
    }
    return path;
}

[[noreturn]] inline void fail(const std::string &what)
{
    std::fprintf(stderr, "fuzz invariant violated: %s\n", what.c_str());
    std::abort();
}

/// The message of a reader error must name the file it is about.
inline void check_message(const std::string &path, const char *what)
{
    const std::string m(what);
    if (m.compare(0, path.size(), path) != 0) {
        fail("reader error does not start with the file's path: '" + m + "'");
    }
}

/// Run f(); hfplant::Error is an accepted refusal, anything else a defect.
template <typename F> void run(const std::string &path, F f)
{
    try {
        f();
    } catch (const hfplant::Error &e) {
        check_message(path, e.what());
    } catch (const std::exception &e) {
        fail(std::string("exception other than hfplant::Error: ") + e.what());
    } catch (...) {
        fail("non-standard exception");
    }
}

} // namespace fuzzplant
