// ecoflight-plan-client's exit code for a reply status (docs/cosimulation.md, "Exit codes").
#pragma once

#include "ecoflight/exit_codes.hpp"
#include "ecoflight/trajopt/trajectory_service.hpp"

namespace ecoflight::trajopt {

/// Whose fault a refusal is decides the code: the request's (kTrajectoryInvalid, 21: do not resend
/// it unchanged) or the service's state (kTrajectoryBusy, 23: queue full or stopping, retry later).
/// A solve without success, and a status this client does not know, is kTrajectoryFailed (22).
/// The retryable class (--retries) is 23 with kTrajectoryServiceLost (24) and kTrajectoryTimeout
/// (20), which come from the client's wait, not from a reply; docs/cosimulation.md has the table.
inline int client_exit_code(ReplyStatus status) {
  switch (status) {
    case ReplyStatus::Ok: return exit_code::kOk;
    case ReplyStatus::InvalidRequest: return exit_code::kTrajectoryInvalid;
    case ReplyStatus::Busy: return exit_code::kTrajectoryBusy;
    case ReplyStatus::MaxIterations:
    case ReplyStatus::Infeasible:
    case ReplyStatus::Error: break;
  }
  return exit_code::kTrajectoryFailed;
}

}  // namespace ecoflight::trajopt
