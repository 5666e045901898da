/// @file hf_port_status.c
/// hf_port_status_t helpers.
#include "hf_port_status.h"

hf_port_status_t hf_port_status_from_core(hf_status_t st)
{
    /* Listed one by one (no default) so that a new core code is a -Wswitch error here. */
    switch (st) {
    case HF_OK:
        return HF_PORT_OK;
    case HF_E_ARG:
        return HF_PORT_E_ARG;
    case HF_E_RANGE:
        return HF_PORT_E_RANGE;
    case HF_E_NOT_WALSH:
        return HF_PORT_E_NOT_WALSH;
    case HF_E_SINGULAR:
        return HF_PORT_E_SINGULAR;
    case HF_E_UNDERACTUATED:
        return HF_PORT_E_UNDERACTUATED;
    case HF_E_CONFIG:
        return HF_PORT_E_CONFIG;
    case HF_E_CAPACITY:
        return HF_PORT_E_CAPACITY;
    }
    return HF_PORT_E_ARG; /* not an hf_status_t value */
}

const char *hf_port_status_str(hf_port_status_t st)
{
    switch (st) {
    case HF_PORT_OK:
    case HF_PORT_E_ARG:
    case HF_PORT_E_RANGE:
    case HF_PORT_E_NOT_WALSH:
    case HF_PORT_E_SINGULAR:
    case HF_PORT_E_UNDERACTUATED:
    case HF_PORT_E_CONFIG:
    case HF_PORT_E_CAPACITY:
        return hf_status_str((hf_status_t)st);
    case HF_PORT_E_IO:
        return "cannot read the file";
    case HF_PORT_E_NOMEM:
        return "out of memory";
    case HF_PORT_E_SYNTAX:
        return "syntax error";
    case HF_PORT_E_MISSING:
        return "missing table or key";
    case HF_PORT_E_TYPE:
        return "value of the wrong type";
    }
    return "unknown status";
}
