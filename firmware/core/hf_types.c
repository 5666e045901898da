/// @file hf_types.c
#include "hf_types.h"
#include "hf_vessel.h"

const char *hf_status_str(hf_status_t st)
{
    switch (st) {
    case HF_OK:
        return "ok";
    case HF_E_ARG:
        return "invalid argument";
    case HF_E_RANGE:
        return "value out of range";
    case HF_E_NOT_WALSH:
        return "configuration matrix has no Walsh structure";
    case HF_E_SINGULAR:
        return "singular matrix";
    case HF_E_UNDERACTUATED:
        return "under-actuated";
    case HF_E_CONFIG:
        return "inconsistent configuration";
    case HF_E_CAPACITY:
        return "compile-time capacity exceeded";
    }
    return "unknown status";
}

const char *hf_thruster_type_str(hf_thruster_type_t t)
{
    switch (t) {
    case HF_THR_TUNNEL:
        return "tunnel";
    case HF_THR_FIXED:
        return "fixed";
    case HF_THR_AZIMUTH:
        return "azimuth";
    case HF_THR_MAIN_RUDDER:
        return "main_rudder";
    case HF_THR_VERTICAL:
        return "vertical";
    case HF_THR_TYPE_COUNT:
        break;
    }
    return "?";
}
