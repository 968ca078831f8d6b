/* Interop, the other directions (issue 10 §2, docs/tooling.md): an Eclipse Cyclone DDS 0.10
 * participant (types from idlc on idl/ecoflight.idl) that asks the Fast DDS services for things.
 *
 *   cyclone_peer request <domain> <prefix> <request_id> <timeout_s>
 *     publishes the paper's landing problem (eqs. 32-33, N = 500, t_f = 22 s, the landing
 *     incentive on) as a TrajectoryRequest, re-sent every 2 s until the trajectory service's
 *     TrajectoryReply with that id arrives (reliable, transient local; about 84 KB, fragmented),
 *     then prints how many TrajectoryAccepted acknowledgements of it came, and the reply: status, energy, iterations, the number of nodes, states and
 *     controls, and the last state, every double as %.17g.
 *   cyclone_peer mode <domain> <prefix> <mode> <timeout_s>
 *     reads PlantState for the current step, publishes a ModeCommand (reliable) that switches
 *     the plant to <mode> (a FlightMode value) 10 steps later, re-sent every 0.5 s, until
 *     PlantState reports that mode; prints the step where it did.
 *
 * Exit 0 on success, 1 when nothing came within the timeout, 2 for usage or DDS errors. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "ecoflight.h"

static dds_entity_t make_topic(dds_entity_t pp, const dds_topic_descriptor_t* desc, const char* prefix, const char* name) {
  char full[256];
  snprintf(full, sizeof full, "%s%s", prefix, name);
  return dds_create_topic(pp, desc, full, NULL, NULL);
}

static dds_qos_t* reliable_qos(int transient_local, int depth) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  if (transient_local) dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

static int writer_matched(dds_entity_t w) {
  dds_publication_matched_status_t st;
  return dds_get_publication_matched_status(w, &st) == DDS_RETCODE_OK && st.current_count > 0;
}

static int reader_matched(dds_entity_t r) {
  dds_subscription_matched_status_t st;
  return dds_get_subscription_matched_status(r, &st) == DDS_RETCODE_OK && st.current_count > 0;
}

/* Takes every TrajectoryAccepted waiting and counts those of request `id`. */
static int take_accepted(dds_entity_t a, uint64_t id) {
  int n = 0;
  void* samples[1] = {NULL};
  dds_sample_info_t info[1];
  while (dds_take(a, samples, info, 1, 1) > 0) {
    const ecoflight_TrajectoryAccepted* acc = samples[0];
    if (info[0].valid_data && acc->request_id == id) ++n;
    dds_return_loan(a, samples, 1);
  }
  return n;
}

static int request(dds_entity_t pp, const char* prefix, uint64_t id, dds_time_t deadline) {
  dds_qos_t* wq = reliable_qos(0, 16);
  dds_qos_t* rq = reliable_qos(1, 32);
  const dds_entity_t wt = make_topic(pp, &ecoflight_TrajectoryRequest_desc, prefix, "ecoflight/trajectory/request");
  const dds_entity_t rt = make_topic(pp, &ecoflight_TrajectoryReply_desc, prefix, "ecoflight/trajectory/reply");
  const dds_entity_t at = make_topic(pp, &ecoflight_TrajectoryAccepted_desc, prefix, "ecoflight/trajectory/accepted");
  const dds_entity_t w = wt < 0 ? wt : dds_create_writer(pp, wt, wq, NULL);
  const dds_entity_t r = rt < 0 ? rt : dds_create_reader(pp, rt, rq, NULL);
  const dds_entity_t a = at < 0 ? at : dds_create_reader(pp, at, wq, NULL);
  dds_delete_qos(wq);
  dds_delete_qos(rq);
  if (w < 0 || r < 0 || a < 0) {
    fprintf(stderr, "request/reply endpoints: %s\n", dds_strretcode(w < 0 ? w : r < 0 ? r : a));
    return 2;
  }
  ecoflight_TrajectoryRequest m;
  memset(&m, 0, sizeof m);
  m.vehicle_id = 1;
  m.request_id = id;
  /* The paper's landing (trajopt::paper_landing): from cruise at 200 m, 11 m/s and 0.3 rad pitch
   * with every rotor at 1172.3 rad/s, to rest on the pad 200 m further on. */
  m.x0[0] = 5870.21, m.x0[2] = 200.0, m.x0[3] = 11.0, m.x0[7] = 0.3;
  for (int i = 12; i < 16; ++i) m.x0[i] = 1172.3;
  m.xf[0] = 6070.21;
  m.tf_s = 22.0;
  m.nodes = 500;
  m.landing_incentive = true;
  m.destination_m[0] = 6070.21;
  dds_time_t next_send = 0;
  int sent = 0, accepted = 0;
  while (dds_time() < deadline) {
    /* The acknowledgement (TrajectoryAccepted) is volatile: send once the service's writer of it
     * has matched our reader too. */
    if (writer_matched(w) && reader_matched(a) && dds_time() >= next_send) {
      if (dds_write(w, &m) == DDS_RETCODE_OK) ++sent;
      next_send = dds_time() + DDS_SECS(2);
    }
    void* samples[1] = {NULL};
    dds_sample_info_t info[1];
    accepted += take_accepted(a, id);
    while (dds_take(r, samples, info, 1, 1) > 0) {
      const ecoflight_TrajectoryReply* rep = samples[0];
      if (info[0].valid_data && rep->request_id == id) {
        const uint32_t n = rep->states._length;
        /* The acknowledgement precedes the reply on another topic: take what has come. */
        dds_sleepfor(DDS_MSECS(100));
        accepted += take_accepted(a, id);
        printf("accepted %d\n", accepted);
        printf("request_id %llu\nsent %d\nstatus %d\nreason %s\nenergy_J %.17g\niterations %u\nnode_times %u\nstates %u\ncontrols %u\n",
               (unsigned long long)rep->request_id, sent, (int)rep->status, rep->reason ? rep->reason : "", rep->energy_J, rep->iterations,
               rep->node_times_s._length, n, rep->controls._length);
        if (n > 0) {
          printf("last_state");
          for (int i = 0; i < 16; ++i) printf(" %.17g", rep->states._buffer[n - 1][i]);
          printf("\nlast_time_s %.17g\n", rep->node_times_s._buffer[rep->node_times_s._length - 1]);
        }
        dds_return_loan(r, samples, 1);
        return 0;
      }
      dds_return_loan(r, samples, 1);
    }
    dds_sleepfor(DDS_MSECS(10));
  }
  fprintf(stderr, "no reply to request %llu within the timeout (sent %d times; writer matched: %d)\n", (unsigned long long)id, sent,
          writer_matched(w));
  return 1;
}

static int mode(dds_entity_t pp, const char* prefix, int want, dds_time_t deadline) {
  dds_qos_t* sq = dds_create_qos();
  dds_qset_reliability(sq, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(sq, DDS_HISTORY_KEEP_LAST, 8);
  dds_qos_t* wq = reliable_qos(0, 16);
  const dds_entity_t st = make_topic(pp, &ecoflight_PlantState_desc, prefix, "ecoflight/plant/state");
  const dds_entity_t mt = make_topic(pp, &ecoflight_ModeCommand_desc, prefix, "ecoflight/cmd/mode");
  const dds_entity_t r = st < 0 ? st : dds_create_reader(pp, st, sq, NULL);
  const dds_entity_t w = mt < 0 ? mt : dds_create_writer(pp, mt, wq, NULL);
  dds_delete_qos(sq);
  dds_delete_qos(wq);
  if (r < 0 || w < 0) {
    fprintf(stderr, "mode endpoints: %s\n", dds_strretcode(r < 0 ? r : w));
    return 2;
  }
  ecoflight_ModeCommand cmd;
  memset(&cmd, 0, sizeof cmd);
  int have_state = 0, sent = 0, before = -1;
  dds_time_t next_send = 0;
  while (dds_time() < deadline) {
    void* samples[1] = {NULL};
    dds_sample_info_t info[1];
    while (dds_take(r, samples, info, 1, 1) > 0) {
      const ecoflight_PlantState* s = samples[0];
      if (info[0].valid_data && s->vehicle_id == 1) {
        if (!have_state) {
          before = (int)s->mode;
          cmd.vehicle_id = 1;
          cmd.step = s->step + 10;
          cmd.sim_time_ns = s->sim_time_ns + 10 * 10000000LL;
          cmd.mode = (ecoflight_FlightMode)want;
          cmd.phase = s->phase;
          cmd.altitude_m = s->x[2];
          cmd.heading_rad = 0.0;
          cmd.airspeed_mps = s->airspeed_mps;
          cmd.trajectory_start_time_ns = -1;
          cmd.target_x_m = NAN;
          cmd.target_y_m = NAN;
          cmd.command_id = 4242;
          have_state = 1;
        }
        if ((int)s->mode == want && sent > 0) {
          printf("mode %d -> %d at step %llu (command for step %llu, sent %d times)\n", before, want, (unsigned long long)s->step,
                 (unsigned long long)cmd.step, sent);
          dds_return_loan(r, samples, 1);
          return 0;
        }
      }
      dds_return_loan(r, samples, 1);
    }
    if (have_state && writer_matched(w) && dds_time() >= next_send) {
      if (dds_write(w, &cmd) == DDS_RETCODE_OK) ++sent;
      next_send = dds_time() + DDS_MSECS(500);
    }
    dds_sleepfor(DDS_MSECS(5));
  }
  fprintf(stderr, "the plant did not report mode %d within the timeout (state seen: %d, sent %d times)\n", want, have_state, sent);
  return 1;
}

int main(int argc, char** argv) {
  if (argc != 6 || (strcmp(argv[1], "request") != 0 && strcmp(argv[1], "mode") != 0)) {
    fprintf(stderr, "usage: %s request|mode domain prefix request_id|mode timeout_s\n", argv[0]);
    return 2;
  }
  const dds_entity_t pp = dds_create_participant((dds_domainid_t)atoi(argv[2]), NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(pp));
    return 2;
  }
  const dds_time_t deadline = dds_time() + (dds_time_t)(atof(argv[5]) * 1e9);
  const int rc = strcmp(argv[1], "request") == 0 ? request(pp, argv[3], strtoull(argv[4], NULL, 10), deadline)
                                                 : mode(pp, argv[3], atoi(argv[4]), deadline);
  dds_delete(pp);
  return rc;
}
