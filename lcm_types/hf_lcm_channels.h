/// @file hf_lcm_channels.h
/// LCM channel names of holdfast (docs/lcm.md), one place for C and C++ (LCM types cannot carry
/// string constants). Plain C99 header, no LCM dependency: the firmware port may include it
/// even where the generated types are not built.
#ifndef HF_LCM_CHANNELS_H
#define HF_LCM_CHANNELS_H

/// measurement_t, plant (sensors) -> controller, every measurement period.
#define HF_LCM_CHAN_MEAS "HF_MEAS"
/// thruster_command_t, controller -> plant / drives.
#define HF_LCM_CHAN_CMD "HF_CMD"
/// thruster_feedback_t, plant / drives -> controller and tools.
#define HF_LCM_CHAN_FEEDBACK "HF_THR_FB"
/// controller_status_t, controller -> tools, every control tick.
#define HF_LCM_CHAN_STATUS "HF_STATUS"
/// setpoint_t, mission -> controller.
#define HF_LCM_CHAN_SETPOINT "HF_SETPOINT"
/// waypoints_t, mission -> controller.
#define HF_LCM_CHAN_WAYPOINTS "HF_WAYPOINTS"
/// fault_injection_t, tools -> plant.
#define HF_LCM_CHAN_FAULT "HF_FAULT"
/// ground_truth_t, plant -> analysis.
#define HF_LCM_CHAN_TRUTH "HF_TRUTH"

/// Default LCM URL: UDP multicast with ttl=0 (never leaves this machine).
#define HF_LCM_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"

#endif
