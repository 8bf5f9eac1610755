#pragma once
// Job ids that cannot be guessed. Without API keys an id is the only thing that guards a job
// (anyone who knows it can read, download and delete), so ids come straight from the OS random
// source: 128 bits per id and no generator state that earlier ids would reveal (a 64-bit
// Mersenne Twister seeded with 32 bits was predicted from 312 of its outputs).

#include <string>

namespace subflow {

/// 32 lower-case hex characters of 128 bits from getrandom(2) (/dev/urandom where the system
/// call is missing). Thread-safe. Throws std::system_error if neither source answers.
std::string random_id();

}  // namespace subflow
