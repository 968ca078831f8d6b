// Process exit codes shared by every ecoflight executable (documented in docs/cosimulation.md).
#pragma once

namespace ecoflight::exit_code {
inline constexpr int kOk = 0;           // finished normally
inline constexpr int kFailure = 1;      // runtime failure not covered below
inline constexpr int kUsage = 2;        // bad command-line flags
inline constexpr int kConfig = 3;       // config file missing, unreadable or invalid
inline constexpr int kNotReady = 4;     // ecoflight-status: a waited-for service did not report ready in time
inline constexpr int kNothingSeen = 5;  // ecoflight-topics, ecoflight-echo: no matching topic, writer or sample within --timeout
// Co-simulation services (docs/cosimulation.md); a clean stop on SIGINT/SIGTERM is kOk.
inline constexpr int kDds = 10;              // DDS participant/topic/reader/writer could not be created
inline constexpr int kLockstepTimeout = 11;  // lockstep: a participant did not deliver its step in time
inline constexpr int kSimulation = 12;       // plant integration failed (CVODE error, non-finite state)
inline constexpr int kParticipantFailed = 13;  // lockstep: a participant the plant waits for reported an error or stopped
inline constexpr int kPlantLost = 14;          // a follower: the plant went silent (sim.peer_timeout_s) or reported an error
inline constexpr int kDuplicateVehicle = 15;   // another service of the same kind already runs this vehicle id on the domain
inline constexpr int kListenFailed = 16;       // ecoflight-foxglove-bridge: cannot listen on its address and port
// Trajectory-optimizer client (ecoflight-plan-client).
inline constexpr int kTrajectoryTimeout = 20;  // no service matched, or no reply, within --timeout
inline constexpr int kTrajectoryInvalid = 21;  // the service rejected the request (reason printed)
inline constexpr int kTrajectoryFailed = 22;   // solved without success: infeasible, iteration limit, solver error
inline constexpr int kTrajectoryBusy = 23;     // the service refused for its own state (queue full): retry later
inline constexpr int kTrajectoryServiceLost = 24;  // the service died (heartbeat lost) while the request was outstanding
// Mission (ecoflight-mission).
inline constexpr int kMissionAborted = 30;  // the mission gave up (no plan, no reply, energy verdict); the report says why
inline constexpr int kMissionHardLanding = 31;  // it touched down, but off the pad or too fast (mission.touchdown_max_*); the report says by how much
}  // namespace ecoflight::exit_code
