#pragma once
// Exit statuses of every metrobot command (documented in README.md, "Exit
// statuses"). One table for the whole CLI so that a script can tell a refused
// input from a paused campaign from a result that must not be trusted.
namespace metrobot::exit_code {

inline constexpr int kOk = 0;          ///< finished; every output written and trusted
inline constexpr int kInternal = 1;    ///< internal error (a bug: please report it)
inline constexpr int kBadInput = 2;    ///< bad input or refused request; nothing written
inline constexpr int kPaused = 3;      ///< SIGINT/SIGTERM: paused after the current step; the resume command is printed
inline constexpr int kPartial = 4;     ///< finished, but some waypoints/targets failed (listed); the rest is written
inline constexpr int kUnreliable = 5;  ///< written, but the tool can tell the result is not to be trusted
                                       ///< (marked `reliable: false` with the reasons in its JSON)
inline constexpr int kNotReady = 6;    ///< `hardware check`: a configured driver or device is unreachable or not
                                       ///< ready to run a campaign (its verdict says why); nothing moved or written

}  // namespace metrobot::exit_code
