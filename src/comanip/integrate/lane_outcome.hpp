#pragma once
// A lanes run's end (batch::LaneOutcome, integrate/batch.hpp) as run() would have reported
// it: its status and message (integrate.hpp, messages.hpp), for any model. Plain code only
// (not for the kernels).
#include <algorithm>
#include <array>
#include <string>

#include "comanip/integrate/batch.hpp"
#include "comanip/integrate/integrate.hpp"
#include "comanip/integrate/messages.hpp"

namespace comanip {

struct LaneEnd {
  Status status;
  std::string message;
};

/// The status and message of run() with max_steps for a lanes outcome of Model.
template <class Model, int n, int ne>
LaneEnd lane_end(const batch::LaneOutcome<n, ne>& o, long max_steps) {
  static_assert(n == Model::dim && ne == Model::n_events);
  using message::at_time;
  switch (o.end) {
    case batch::End::completed: return {Status::completed, ""};
    case batch::End::event:
    case batch::End::event_underflow: {
      std::array<bool, Model::n_events> fired{};
      std::copy(o.fired, o.fired + ne, fired.begin());
      return {event_status<Model>(fired), message::events(fired, Model::event_names, o.t_end)};
    }
    case batch::End::step_limit: return {Status::step_limit, at_time(message::step_limit(max_steps), o.t_end)};
    case batch::End::non_finite: return {Status::non_finite, at_time(message::non_finite, o.t_end)};
    case batch::End::underflow: return {Status::solver_failure, at_time(message::step_underflow(o.dt), o.t_end)};
    case batch::End::initial_non_finite: return {Status::non_finite, message::initial_non_finite};
  }
  return {Status::non_finite, message::non_finite};
}

}  // namespace comanip
