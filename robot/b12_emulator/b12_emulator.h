#pragma once
/// @file
/// An RWI B12 base on a pseudo-terminal: speaks the B12 language (docs/b12.md) on the pty's
/// master side and drives a sim::World, so a driver on the slave side moves the simulator
/// through a real tty.
///
/// Simulated time is locked to wall-clock time: each turn of the loop steps the world until its
/// time catches up with steady_clock since Start (or Run). What the emulator does:
///   - prompt '*' after every command; echo in full duplex (until HD); UM is echoed always;
///   - TV TA RV RA T> T< R> R< T+ T- R+ R- TH RH KI act on the world (counts → SI with the
///     config's calibration; the base's clockwise-positive rotation → the world's CCW);
///   - TW RW CL BV BC BS are answered "TAG HEX";
///   - SD (items of A0A7A) and SP (period, 1/256 s) set up the periodic status report;
///   - WD (1/256 s, 0 disarms): if not re-armed in time, both axes halt and the base sends
///     "%WDT motors stopped".
/// Emulator conventions the real base may not share (docs/b12.md, "not verified"): TSF/RSF bit
/// 0x01 = the axis has an unfinished command, bit 0x100 = moving backwards / clockwise; BBS bit i
/// cleared = FBN switch i closed since the last report (latched so a short bump is never
/// missed); BPX/BPY are the dead-reckoned displacement from the start position in world axes.
///
/// Bounded: every buffer has a fixed capacity (the constants below, docs/b12.md "Limits"), so a
/// host that floods the line, or never reads it, cannot grow the emulator's memory:
///   - host → base: at most kB12ReadPerTurnBytes are read per turn of the loop; the rest waits
///     in the pty, whose kernel buffer is bounded, so a host writing faster than the base reads
///     is blocked (or gets EAGAIN) as on a pty; a command line is cut at kB12MaxCommandLength;
///   - base → host: bytes the pty does not take (the host is not reading) are dropped, as on a
///     serial line without flow control; bytes held back by a reply delay are queued up to
///     kB12HeldBackCapacityBytes, and beyond that dropped; both are counted;
///   - the log of the line keeps the last kB12LogCapacityBytes (bytes plus a per-entry charge),
///     the event lists the last kB12EventHistory events each; counters() has the totals.
/// The loop checks its stop flag between turns, and a turn does a bounded amount of work, so
/// Stop() (or the flag of Run) takes effect within milliseconds even under a flood.
///
/// The link (--link of fbn b12-emulator): the emulator makes a symlink to its pty slave only
/// where nothing is, or over a stale link (a symlink to a /dev/pts/N that no longer exists: its
/// emulator died). Anything else there (a file, a folder, a device, a FIFO, another symlink, the
/// link of a live emulator) is refused with B12LinkError and left untouched. It removes the
/// link on exit only if it is still the one it made.
///
/// Thread safety: Start() runs the loop on a thread of its own; every public accessor locks.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "robot/b12/b12_config.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace fbn::robot {

/// Faults the emulator can inject on the line (all off by default). Random faults draw from a
/// local std::mt19937_64 seeded with `seed` (reseeded by SetFaults), never from global state.
struct B12FaultOptions {
  double reply_delay_s = 0.0;  ///< hold every byte to the host back this long
  /// If > 0, every n-th status report has one item corrupted (a hex digit of TPH turned into
  /// '#'), so the host sees line garbage in the middle of a report.
  int corrupt_every_nth_report = 0;
  /// If > 0, every n-th status report loses its last item (RSF), as if bytes were dropped.
  int truncate_every_nth_report = 0;
  /// Each byte to the host is lost with this probability (0 … 1).
  double drop_probability = 0.0;
  /// After each LF to the host, with this probability (0 … 1), 1 … kMaxGarbageBytes random bytes
  /// are inserted; they are never CR, LF, '*' or '%', so they always damage the line they start
  /// instead of forming a prompt, a message or a line of their own.
  double garbage_probability = 0.0;
  std::uint64_t seed = 1;  ///< of the drop and garbage draws
  /// If >= 0: at this emulator time (since start) the line is closed as CloseLine() does, ...
  double close_line_at_s = -1.0;
  /// ... and after this long it is reopened as ReopenLine() does (negative: it stays closed).
  double line_down_s = 1.0;
};

inline constexpr int kMaxGarbageBytes = 8;

/// @name Capacities (docs/b12.md, "Limits")
/// @{
/// The retained log of the line: entries are dropped oldest first once their bytes plus
/// sizeof(B12LogEntry) each pass this. 1 MiB is over four minutes of a 19200-baud line in both
/// directions, and some hundred times what the driver's tests exchange.
inline constexpr std::size_t kB12LogCapacityBytes = std::size_t{1} << 20;
/// Bytes to the host held back by a reply delay (bytes plus a per-chunk charge); beyond it the
/// base's bytes are dropped. 256 KiB is over two minutes of a 19200-baud line.
inline constexpr std::size_t kB12HeldBackCapacityBytes = std::size_t{256} << 10;
/// Host bytes read per turn of the loop: bounds a turn's work, so the stop flag, the world's
/// steps, reports and the watchdog are never starved by a flood.
inline constexpr std::size_t kB12ReadPerTurnBytes = 1024;
/// A command line is cut at this many characters (the rest up to CR/LF is ignored).
inline constexpr std::size_t kB12MaxCommandLength = 64;
/// Halts, watchdog firings and line cuts kept, each (the latest); counters() has the totals.
inline constexpr std::size_t kB12EventHistory = 1024;
/// @}

/// A --link path the emulator will not use (something other than an absent path or a stale
/// link is there, or its folder is missing): bad input. The message names the path and what is
/// there.
class B12LinkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One message per bad field ("drop_probability: 2: must be in [0, 1]"), empty when valid.
std::string ValidateB12FaultOptions(const B12FaultOptions& faults);

struct B12EmulatorOptions {
  B12Config config;  ///< calibration used to turn counts into SI units
  /// If not empty, a symlink to the pty slave is made here: only an absent path or a stale link
  /// is replaced (see the file comment); anything else throws B12LinkError.
  std::string link_path;
  B12FaultOptions faults;
};

/// The base told to stop an axis: by the host (TH, RH, KI) or by its own watchdog (WD).
struct B12HaltEvent {
  double time_s = 0.0;  ///< since the emulator started (start_time())
  std::string cause;    ///< "TH", "RH", "KI" or "WD"
};

/// One chunk of bytes on the line.
struct B12LogEntry {
  double time_s = 0.0;     ///< since the emulator started
  bool from_host = false;  ///< host → base if true
  std::string bytes;       ///< as read, or as written to the host (after the line's faults)
};

/// Totals since the emulator started (nothing here is bounded by the capacities above).
struct B12LineCounters {
  std::int64_t bytes_from_host = 0;        ///< read from the line
  std::int64_t bytes_to_host = 0;          ///< written to the line
  std::int64_t bytes_to_host_dropped = 0;  ///< not taken by the pty, the line down, or over the
                                           ///< held-back capacity (fault drops not included)
  std::int64_t commands = 0;               ///< command lines executed or rejected
  std::int64_t rejected_commands = 0;
  std::int64_t halts = 0;
  std::int64_t watchdog_firings = 0;
  std::int64_t line_cuts = 0;
  std::int64_t log_entries_discarded = 0;  ///< the oldest, over kB12LogCapacityBytes
};

/// What the emulated base's world says of the run, for checking a run against.
struct B12GroundTruth {
  sim::Pose2 pose_W;           ///< the base's true pose now, in the scene's world frame
  int collisions = 0;          ///< contacts of the base with walls and obstacles (sim::World)
  double path_length_m = 0.0;  ///< the length of the true path since the start
  double time_s = 0.0;         ///< simulated time
};

class B12Emulator {
 public:
  /// Builds the world and opens the pty (the slave raw 8N1). Throws B12LinkError for a link path
  /// it will not use, std::runtime_error if the pty or the link cannot be made otherwise,
  /// std::invalid_argument for a scene the world rejects or fault options
  /// ValidateB12FaultOptions refuses.
  B12Emulator(const sim::Scene& scene, const B12EmulatorOptions& options);
  ~B12Emulator();  ///< stops the thread, closes the pty, removes the link if still its own
  B12Emulator(const B12Emulator&) = delete;
  B12Emulator& operator=(const B12Emulator&) = delete;

  /// Runs the loop on a background thread until Stop() or destruction.
  void Start();
  void Stop();
  /// Runs the loop on the calling thread until *stop becomes true.
  void Run(const std::atomic<bool>& stop);

  /// The pty slave's path (/dev/pts/N); the driver opens this or the link.
  std::string slave_path() const;

  /// @name Fault injection (thread-safe)
  /// @{
  /// Closes the line as an unplugged cable would: the pty goes away (the host's reads fail) and
  /// the link is removed. The emulated base keeps running: only its watchdog stops it. Returns
  /// the emulator time (since start) of the cut.
  double CloseLine();
  /// Opens a new pty and links the same path to it: the line is back. Throws like the
  /// constructor if the link path is taken meanwhile.
  void ReopenLine();
  /// Replaces the fault options from now on (reseeding the random draws); bytes already held
  /// back by a reply delay keep their time; a line down from a scheduled cut comes back unless
  /// the new options schedule one too. Throws std::invalid_argument like the constructor (and
  /// std::runtime_error if the line cannot be reopened).
  void SetFaults(const B12FaultOptions& faults);
  /// @}

  /// @name Observation (thread-safe)
  /// @{
  /// The retained log, oldest first: the latest kB12LogCapacityBytes of the line (complete as
  /// long as counters().log_entries_discarded is 0).
  std::vector<B12LogEntry> log() const;
  /// The host → base bytes of the retained log, concatenated.
  std::string host_bytes() const;
  B12LineCounters counters() const;
  /// Commands the emulator could not read (unknown mnemonic, bad argument).
  std::int64_t rejected_commands() const;
  /// Times (since start) at which the watchdog fired (the latest kB12EventHistory).
  std::vector<double> watchdog_firings_s() const;
  /// The TH, RH and KI the base obeyed and the watchdog firings, in order (the latest
  /// kB12EventHistory).
  std::vector<B12HaltEvent> halts() const;
  /// Times (since start) at which the line was closed (CloseLine or close_line_at_s; the latest
  /// kB12EventHistory).
  std::vector<double> line_cuts_s() const;
  /// The steady_clock instant all the emulator's times count from.
  std::chrono::steady_clock::time_point start_time() const;
  /// Time (since start) of the last WD command; negative if none yet.
  double last_watchdog_refresh_s() const;
  /// The ground truth now.
  B12GroundTruth ground_truth() const;
  /// Runs fn on the world under the emulator's lock (ground truth for tests; do not keep refs).
  void WithWorld(const std::function<void(sim::World&)>& fn);
  /// @}

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot
