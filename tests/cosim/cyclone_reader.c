/* Interop check: an Eclipse Cyclone DDS 0.10 reader (types from idlc on idl/ecoflight.idl) reads
 * the Fast DDS services' PlantState, EnergyState, AirspeedCommand and ServiceStatus topics.
 * Usage: cyclone_reader <domain> <topic prefix> <samples per topic> <timeout s> [airspeed_cmd_mps]
 * Exit 0 when every topic delivered the samples, 1 otherwise (2: usage/DDS error).
 * With airspeed_cmd_mps (the other direction): only PlantState is read, and Cyclone publishes
 * AirspeedCommand (reliable) stamped with the latest plant time until the Fast DDS plant reports
 * that set-point in PlantState.airspeed_setpoint_mps. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "ecoflight.h"

int main(int argc, char** argv) {
  if (argc != 5 && argc != 6) {
    fprintf(stderr, "usage: %s domain prefix samples timeout_s [airspeed_cmd_mps]\n", argv[0]);
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const char* prefix = argv[2];
  const int want = atoi(argv[3]);
  const double timeout_s = atof(argv[4]);
  const int command_mode = argc == 6;
  const double command_mps = command_mode ? atof(argv[5]) : 0.0;
  const dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(pp));
    return 2;
  }
  enum { N = 4 };
  const dds_topic_descriptor_t* descs[N] = {&ecoflight_PlantState_desc, &ecoflight_EnergyState_desc, &ecoflight_ServiceStatus_desc,
                                            &ecoflight_AirspeedCommand_desc};
  const char* names[N] = {"ecoflight/plant/state", "ecoflight/energy/state", "ecoflight/status", "ecoflight/cmd/airspeed"};
  dds_entity_t readers[N];
  int got[N] = {0, 0, 0, 0};
  for (int i = 0; i < N; ++i) {
    char topic_name[256];
    snprintf(topic_name, sizeof topic_name, "%s%s", prefix, names[i]);
    dds_qos_t* q = dds_create_qos();
    if (i == 2) {
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    } else if (i == 3) {
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    } else {
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
    }
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 8);
    const dds_entity_t t = dds_create_topic(pp, descs[i], topic_name, NULL, NULL);
    readers[i] = t < 0 ? t : dds_create_reader(pp, t, q, NULL);
    dds_delete_qos(q);
    if (readers[i] < 0) {
      fprintf(stderr, "reader for %s: %s\n", topic_name, dds_strretcode(readers[i]));
      return 2;
    }
  }
  const dds_time_t deadline = dds_time() + (dds_time_t)(timeout_s * 1e9);
  if (command_mode) {
    char topic_name[256];
    snprintf(topic_name, sizeof topic_name, "%s%s", prefix, "ecoflight/cmd/airspeed");
    const dds_entity_t t = dds_create_topic(pp, &ecoflight_AirspeedCommand_desc, topic_name, NULL, NULL);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 16);
    const dds_entity_t w = t < 0 ? t : dds_create_writer(pp, t, q, NULL);
    dds_delete_qos(q);
    if (w < 0) {
      fprintf(stderr, "writer: %s\n", dds_strretcode(w));
      return 2;
    }
    ecoflight_AirspeedCommand cmd;
    memset(&cmd, 0, sizeof cmd);
    int echoed = 0, sent = 0, have_plant = 0;
    while (dds_time() < deadline && !echoed) {
      void* samples[1] = {NULL};
      dds_sample_info_t info[1];
      while (dds_take(readers[0], samples, info, 1, 1) > 0) {
        if (info[0].valid_data) {
          const ecoflight_PlantState* s = samples[0];
          cmd.vehicle_id = s->vehicle_id;
          cmd.sim_time_ns = s->sim_time_ns;
          cmd.step = s->step;
          have_plant = 1;
          if (sent && !echoed && s->airspeed_setpoint_mps == command_mps) {
            echoed = 1;
            printf("plant set-point %.3f m/s at step %llu (airspeed %.3f m/s) after %d Cyclone commands\n",
                   s->airspeed_setpoint_mps, (unsigned long long)s->step, s->airspeed_mps, sent);
          }
        }
        dds_return_loan(readers[0], samples, 1);
        samples[0] = NULL;
      }
      if (have_plant && !echoed) {
        cmd.airspeed_mps = command_mps;
        if (dds_write(w, &cmd) >= 0) ++sent;
      }
      dds_sleepfor(DDS_MSECS(20));
    }
    dds_delete(pp);
    return echoed ? 0 : 1;
  }
  while (dds_time() < deadline && (got[0] < want || got[1] < want || got[2] < 1 || got[3] < want)) {
    for (int i = 0; i < N; ++i) {
      void* samples[1] = {NULL};
      dds_sample_info_t info[1];
      while (dds_take(readers[i], samples, info, 1, 1) > 0) {
        if (info[0].valid_data) {
          ++got[i];
          if (i == 0 && got[0] == want) {
            const ecoflight_PlantState* s = samples[0];
            printf("PlantState vehicle %u step %llu t %lld ns airspeed %.6f m/s z %.3f m\n", s->vehicle_id,
                   (unsigned long long)s->step, (long long)s->sim_time_ns, s->airspeed_mps, s->x[2]);
          }
          if (i == 1 && got[1] == want) {
            const ecoflight_EnergyState* e = samples[0];
            printf("EnergyState step %llu epm_model %.6f J/m energy_eq28 %.3f J\n", (unsigned long long)e->step, e->epm_model_Jpm,
                   e->energy_eq28_J);
          }
          if (i == 3 && got[3] == want) {
            const ecoflight_AirspeedCommand* c = samples[0];
            printf("AirspeedCommand step %llu airspeed_cmd %.6f m/s active %d\n", (unsigned long long)c->step, c->airspeed_mps,
                   (int)c->regulator_active);
          }
          if (i == 2 && got[2] == 1) {
            const ecoflight_ServiceStatus* st = samples[0];
            printf("ServiceStatus service '%s' state %d\n", st->service, (int)st->state);
          }
        }
        dds_return_loan(readers[i], samples, 1);
        samples[0] = NULL;
      }
    }
    dds_sleepfor(DDS_MSECS(5));
  }
  printf("received: plant %d, energy %d, status %d, airspeed command %d\n", got[0], got[1], got[2], got[3]);
  dds_delete(pp);
  return (got[0] >= want && got[1] >= want && got[2] >= 1 && got[3] >= want) ? 0 : 1;
}
