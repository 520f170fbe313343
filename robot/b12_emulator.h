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
/// Every byte in both directions is kept in a log for tests. Thread safety: Start() runs the loop
/// on a thread of its own; every public accessor locks.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "robot/b12_config.h"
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

/// One message per bad field ("drop_probability: 2: must be in [0, 1]"), empty when valid.
std::string ValidateB12FaultOptions(const B12FaultOptions& faults);

struct B12EmulatorOptions {
  B12Config config;       ///< calibration used to turn counts into SI units
  std::string link_path;  ///< if not empty, a symlink to the pty slave (replaced if present)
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
  std::string bytes;
};

class B12Emulator {
 public:
  /// Builds the world and opens the pty (the slave raw 8N1). Throws std::runtime_error if the pty
  /// or the link cannot be made, std::invalid_argument for a scene the world rejects or fault
  /// options ValidateB12FaultOptions refuses.
  B12Emulator(const sim::Scene& scene, const B12EmulatorOptions& options);
  ~B12Emulator();  ///< stops the thread, closes the pty, removes the link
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
  /// Opens a new pty and links the same path to it: the line is back.
  void ReopenLine();
  /// Replaces the fault options from now on (reseeding the random draws); bytes already held
  /// back by a reply delay keep their time; a line down from a scheduled cut comes back unless
  /// the new options schedule one too. Throws std::invalid_argument like the constructor (and
  /// std::runtime_error if the line cannot be reopened).
  void SetFaults(const B12FaultOptions& faults);
  /// @}

  /// @name Observation (thread-safe)
  /// @{
  std::vector<B12LogEntry> log() const;
  /// All host → base bytes, concatenated.
  std::string host_bytes() const;
  /// Commands the emulator could not read (unknown mnemonic, bad argument).
  int rejected_commands() const;
  /// Times (since start) at which the watchdog fired.
  std::vector<double> watchdog_firings_s() const;
  /// Every TH, RH and KI the base obeyed and every watchdog firing, in order.
  std::vector<B12HaltEvent> halts() const;
  /// Times (since start) at which the line was closed (CloseLine or close_line_at_s).
  std::vector<double> line_cuts_s() const;
  /// The steady_clock instant all the emulator's times count from.
  std::chrono::steady_clock::time_point start_time() const;
  /// Time (since start) of the last WD command; negative if none yet.
  double last_watchdog_refresh_s() const;
  /// Runs fn on the world under the emulator's lock (ground truth for tests; do not keep refs).
  void WithWorld(const std::function<void(sim::World&)>& fn);
  /// @}

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot
