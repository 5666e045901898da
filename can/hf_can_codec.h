/// @file hf_can_codec.h
/// holdfast thruster CAN protocol: pack and unpack the frames of can/holdfast.dbc (docs/can.md)
/// from and to plain structs in SI units, with the end-to-end protection every frame carries:
/// a 4-bit rolling counter (bits 52..55) and a CRC-8/SAE-J1850 in byte 7 over the data ID (the
/// 11-bit identifier as two bytes, low byte first) and bytes 0..6.
///
/// Portable C99 for the controller, the plant's drive emulation and a Cortex-M drive: no heap,
/// no OS or stdio header, float arithmetic only (no double, no libm call), caller-owned structs.
/// Every function is O(1) (a frame is 8 bytes) and reentrant; only the sequence checker has state.
///
/// Receiving, in this order: hf_can_frame_kind() (which frame, which thruster), hf_can_unpack_*()
/// (length, identifier, CRC, ranges), then hf_can_seq_check() on the counter of a frame that
/// unpacked. Timeouts are the receiver's (the codec has no clock): docs/can.md gives them.
#ifndef HF_CAN_CODEC_H
#define HF_CAN_CODEC_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/// Thrusters one bus addresses: identifiers are a base per frame kind + the thruster index.
#define HF_CAN_MAX_THRUSTERS 16u

/// Identifier of the controller heartbeat (one frame, controller -> all drives).
#define HF_CAN_ID_HEARTBEAT 0x080u
/// Identifier base of the thruster commands: HF_CAN_ID_THR_CMD + index, controller -> drive.
#define HF_CAN_ID_THR_CMD 0x100u
/// Identifier base of the thruster feedback: HF_CAN_ID_THR_FB + index, drive -> controller.
#define HF_CAN_ID_THR_FB 0x180u
/// Identifier base of the drive status: HF_CAN_ID_DRV_STATUS + index, drive -> controller.
#define HF_CAN_ID_DRV_STATUS 0x200u

/// Payload length of every frame, bytes (classic CAN; the same 8 bytes in a CAN FD frame).
#define HF_CAN_DLC 8u
/// Byte that holds the CRC (the last one).
#define HF_CAN_CRC_BYTE 7u
/// First bit of the 4-bit counter (high nibble of byte 6).
#define HF_CAN_COUNTER_BIT 52u

/// Codec status. HF_CAN_OK is zero, errors are negative.
typedef enum {
    HF_CAN_OK = 0,
    HF_CAN_E_ARG = -1,     ///< NULL pointer, thruster index >= 16, counter > 15, bad config
    HF_CAN_E_ID = -2,      ///< identifier not of the frame kind asked for, or not 11-bit
    HF_CAN_E_DLC = -3,     ///< payload length is not 8
    HF_CAN_E_CRC = -4,     ///< CRC byte does not match the data ID and bytes 0..6
    HF_CAN_E_RANGE = -5,   ///< a value outside its valid range (not the Invalid code), an
                           ///< infinity, a NaN where none is allowed, a reserved enum value or bit
    HF_CAN_E_REPEAT = -6,  ///< counter repeated more often than the tolerance allows
    HF_CAN_E_SEQUENCE = -7 ///< counter jumped by more than the tolerance allows (frames lost)
} hf_can_status_t;

/// One classic CAN frame as SocketCAN's struct can_frame carries it (11-bit identifier).
typedef struct {
    uint32_t id;     ///< identifier, 0..0x7FF; SocketCAN's can_id as received (with its
                     ///< EFF / RTR / ERR flag bits set it is not a holdfast frame: HF_CAN_E_ID)
    uint8_t len;     ///< payload length, 0..8 (8 for every holdfast frame)
    uint8_t data[8]; ///< payload
} hf_can_frame_t;

/// Frame kinds, as hf_can_frame_kind() reports them.
typedef enum {
    HF_CAN_KIND_UNKNOWN = 0, ///< not a holdfast identifier
    HF_CAN_KIND_HEARTBEAT,   ///< CtrlHeartbeat
    HF_CAN_KIND_THR_CMD,     ///< ThrCmdNN
    HF_CAN_KIND_THR_FB,      ///< ThrFbNN
    HF_CAN_KIND_DRV_STATUS   ///< DrvStatusNN
} hf_can_kind_t;

/// Controller modes (CtrlMode; the values of thruster_command_t.MODE_*).
enum { HF_CAN_MODE_IDLE = 0, HF_CAN_MODE_DP = 1, HF_CAN_MODE_TRACK = 2, HF_CAN_MODE_MANUAL = 3 };
/// Controller health (Health).
enum { HF_CAN_HEALTH_OK = 0, HF_CAN_HEALTH_DEGRADED = 1, HF_CAN_HEALTH_FAULT = 2 };
/// What the command's set point is (SpMode, the DBC multiplexer).
enum { HF_CAN_SP_THRUST = 0, HF_CAN_SP_SPEED = 1 };
/// Drive states (State).
enum {
    HF_CAN_DRV_OFF = 0,
    HF_CAN_DRV_READY = 1,
    HF_CAN_DRV_RUNNING = 2,
    HF_CAN_DRV_TRIPPED = 3,
    HF_CAN_DRV_LOCAL = 4
};
/// Fault bits of ThrFb and DrvStatus (the values of thruster_feedback_t.FAULT_*;
/// FAULT_FEEDBACK_LOST 64 is not sent: the receiver sets it when feedback times out or a value is
/// Invalid).
enum {
    HF_CAN_FAULT_FAILED = 1,
    HF_CAN_FAULT_POWER_LOST = 2,
    HF_CAN_FAULT_ANGLE_STUCK = 4,
    HF_CAN_FAULT_SATURATED = 8,
    HF_CAN_FAULT_BAD_COMMAND = 16,
    HF_CAN_FAULT_NO_COMMAND = 32,
    HF_CAN_FAULT_MASK = 63 ///< every bit the frames carry
};
/// Drive fault bits of DrvStatus (bit 128 reserved, sent 0).
enum {
    HF_CAN_DRVF_OVERCURRENT = 1,
    HF_CAN_DRVF_DC_OVERVOLTAGE = 2,
    HF_CAN_DRVF_DC_UNDERVOLTAGE = 4,
    HF_CAN_DRVF_OVERTEMP = 8,
    HF_CAN_DRVF_SENSOR = 16,
    HF_CAN_DRVF_E2E = 32,
    HF_CAN_DRVF_HEARTBEAT_LOST = 64,
    HF_CAN_DRVF_MASK = 127
};

/// CtrlHeartbeat (HF_CAN_ID_HEARTBEAT), controller -> all drives, 10 Hz.
typedef struct {
    uint16_t enabled_mask;   ///< bit i: thruster i should run; bits >= n_thrusters must be 0
    uint16_t available_mask; ///< bit i: thruster i is used by the allocation; same rule
    uint8_t ctrl_mode;       ///< HF_CAN_MODE_*, 0..3
    uint8_t health;          ///< HF_CAN_HEALTH_*, 0..2
    uint8_t n_thrusters;     ///< thrusters of the vessel, 0..16
    uint8_t counter;         ///< rolling counter, 0..15
} hf_can_heartbeat_t;

/// ThrCmdNN (HF_CAN_ID_THR_CMD + thruster), controller -> drive, every control period.
typedef struct {
    uint8_t thruster;  ///< thruster index, 0..15 (vessel file order)
    uint8_t sp_mode;   ///< HF_CAN_SP_THRUST: thrust_N is sent; HF_CAN_SP_SPEED: speed_rps is
    float thrust_N;    ///< thrust set point, N, [-2e6, 2e6] (0.25 N steps); NaN = Invalid (the
                       ///< drive stops and reports BAD_COMMAND). Unpack: NaN when sp_mode is SPEED.
    float speed_rps;   ///< shaft speed set point, rev/s, [-66.67, 66.67] (= +-4000 rpm, 0.001 rpm
                       ///< steps on the wire); NaN = Invalid. Unpack: NaN when sp_mode is THRUST.
    float angle_rad;   ///< azimuth / rudder angle, rad, [-3.1416, 3.1416] (1e-4 rad steps);
                       ///< NaN = hold the present angle; 0 for thrusters that do not turn
    bool enable;       ///< true: run; false: stop (zero thrust)
    uint8_t ctrl_mode; ///< HF_CAN_MODE_*, 0..3
    uint8_t counter;   ///< rolling counter, 0..15
} hf_can_thr_cmd_t;

/// ThrFbNN (HF_CAN_ID_THR_FB + thruster), drive -> controller, every control period.
typedef struct {
    uint8_t thruster; ///< thruster index, 0..15
    float thrust_N;   ///< delivered thrust (estimate), N, [-2e6, 2e6] (4 N steps); NaN = n/a
    float speed_rps;  ///< shaft speed, rev/s, [-66.67, 66.67] (0.5 rpm steps); NaN = n/a
    float angle_rad;  ///< azimuth / rudder angle, rad, [-3.1424, 3.1424] (0.0016 rad); NaN = n/a
    uint8_t faults;   ///< HF_CAN_FAULT_* bits (bits above HF_CAN_FAULT_MASK: HF_CAN_E_RANGE)
    uint8_t counter;  ///< rolling counter, 0..15
} hf_can_thr_fb_t;

/// DrvStatusNN (HF_CAN_ID_DRV_STATUS + thruster), drive -> controller, 1 Hz.
typedef struct {
    uint8_t thruster;      ///< thruster index, 0..15
    uint8_t state;         ///< HF_CAN_DRV_*, 0..4
    float dc_link_V;       ///< DC-link voltage, V, [0, 2000] (0.5 V steps); NaN = n/a
    float motor_temp_degC; ///< motor temperature, degree Celsius, [-40, 200] (1 degC); NaN = n/a
    uint8_t faults;        ///< HF_CAN_FAULT_* bits, as in hf_can_thr_fb_t
    uint8_t drive_faults;  ///< HF_CAN_DRVF_* bits (bit 128: HF_CAN_E_RANGE)
    uint8_t rx_errors;     ///< command frames rejected since power-up, saturating at 255
    uint8_t counter;       ///< rolling counter, 0..15
} hf_can_drv_status_t;

/// CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, no reflection, xorout 0xFF; "123456789" gives 0x4B)
/// of `len` bytes. `data` may be NULL when len is 0 (gives 0x00). Bitwise, 8 steps per byte.
uint8_t hf_can_crc8_j1850(const uint8_t *data, uint32_t len);

/// The frame's E2E CRC: CRC-8/SAE-J1850 over (id & 0xFF, id >> 8, data[0..6]). `data` holds at
/// least 7 bytes.
uint8_t hf_can_frame_crc(uint32_t id, const uint8_t *data);

/// The next transmit counter: (counter + 1) mod 16 (counter > 15 is taken mod 16 first).
uint8_t hf_can_counter_next(uint8_t counter);

/// Which frame an identifier is, and for per-thruster frames the thruster index (0..15) into
/// *thruster (may be NULL; 0 for the heartbeat). HF_CAN_KIND_UNKNOWN for any other identifier.
hf_can_kind_t hf_can_frame_kind(uint32_t id, uint8_t *thruster);

/// Pack a heartbeat into *out (id, len 8, data with counter and CRC). HF_CAN_E_RANGE (mode,
/// health, n_thrusters out of range, a mask bit at or above n_thrusters) or HF_CAN_E_ARG (NULL,
/// counter > 15): *out is not written.
hf_can_status_t hf_can_pack_heartbeat(const hf_can_heartbeat_t *msg, hf_can_frame_t *out);
/// Unpack a heartbeat: checks id, length 8, CRC, then every field's range. On any error *out is
/// not written. Does not check the counter sequence (hf_can_seq_check()).
hf_can_status_t hf_can_unpack_heartbeat(const hf_can_frame_t *in, hf_can_heartbeat_t *out);

/// Pack a thruster command. The set point sp_mode selects is rounded to the nearest step; NaN
/// encodes Invalid; a finite value outside its range, an infinity, or an unknown sp_mode or
/// ctrl_mode: HF_CAN_E_RANGE. NULL, thruster > 15, counter > 15: HF_CAN_E_ARG. On error *out is
/// not written (clamp to the vessel's ratings before packing).
hf_can_status_t hf_can_pack_thr_cmd(const hf_can_thr_cmd_t *msg, hf_can_frame_t *out);
/// Unpack a thruster command (id must be HF_CAN_ID_THR_CMD + 0..15). Invalid set point / angle
/// give NaN; the set point sp_mode does not select is NaN; a raw value outside the valid range,
/// SpMode 2 or 3: HF_CAN_E_RANGE. On any error *out is not written.
hf_can_status_t hf_can_unpack_thr_cmd(const hf_can_frame_t *in, hf_can_thr_cmd_t *out);

/// Pack thruster feedback; NaN encodes Invalid, otherwise as hf_can_pack_thr_cmd().
hf_can_status_t hf_can_pack_thr_fb(const hf_can_thr_fb_t *msg, hf_can_frame_t *out);
/// Unpack thruster feedback; Invalid gives NaN, otherwise as hf_can_unpack_thr_cmd().
hf_can_status_t hf_can_unpack_thr_fb(const hf_can_frame_t *in, hf_can_thr_fb_t *out);

/// Pack a drive status; NaN encodes Invalid, otherwise as hf_can_pack_thr_cmd().
hf_can_status_t hf_can_pack_drv_status(const hf_can_drv_status_t *msg, hf_can_frame_t *out);
/// Unpack a drive status; Invalid gives NaN, otherwise as hf_can_unpack_thr_cmd().
hf_can_status_t hf_can_unpack_drv_status(const hf_can_frame_t *in, hf_can_drv_status_t *out);

/// Tolerance of the receive counter check.
typedef struct {
    uint8_t max_lost;   ///< frames that may be missing between two accepted ones, 0..14
                        ///< (0: every step must be +1). A larger step is HF_CAN_E_SEQUENCE.
    uint8_t max_repeat; ///< consecutive repeats of one counter value accepted (0: none). The
                        ///< repeated frame's data is accepted while within the tolerance.
} hf_can_seq_config_t;

/// Receive counter state of ONE identifier (one per frame kind and thruster). Caller-owned.
typedef struct {
    hf_can_seq_config_t cfg; ///< tolerance, copied at init
    bool synced;             ///< a counter has been seen since init / reset
    uint8_t last;            ///< last accepted (or resynchronising) counter
    uint8_t repeats;         ///< consecutive repeats of `last` so far
    uint32_t n_ok;           ///< frames accepted (counted, saturating)
    uint32_t n_lost;         ///< frames missing inside accepted steps (sum of step - 1)
    uint32_t n_repeat;       ///< repeats seen, accepted or not
    uint32_t n_rejected;     ///< frames refused (HF_CAN_E_REPEAT or HF_CAN_E_SEQUENCE)
} hf_can_seq_t;

/// Set the tolerance and reset. HF_CAN_E_ARG for NULL or max_lost > 14 (a step of 16 cannot be
/// told from a repeat); *self untouched then.
hf_can_status_t hf_can_seq_init(hf_can_seq_t *self, const hf_can_seq_config_t *cfg);
/// Forget the sequence (after a timeout): the next counter is accepted as the first. Counts stay.
void hf_can_seq_reset(hf_can_seq_t *self);
/// Check the counter of a frame that unpacked. step = (counter - last) mod 16:
/// first frame after init/reset: accepted (HF_CAN_OK); step 1..max_lost+1: accepted, step - 1
/// frames counted lost; step 0: accepted while repeats <= max_repeat, else HF_CAN_E_REPEAT;
/// any larger step: HF_CAN_E_SEQUENCE and the sequence restarts from this counter (the next +1
/// frame is accepted). counter > 15: HF_CAN_E_ARG, state untouched.
hf_can_status_t hf_can_seq_check(hf_can_seq_t *self, uint8_t counter);

/// Layout of one scaled signal, as the DBC gives it (for the DBC check in tests/can).
typedef struct {
    const char *frame; ///< DBC message name without the thruster number (ThrCmd, ...)
    const char *name;  ///< DBC signal name
    int32_t bias;      ///< raw value of physical 0: physical = (raw - bias) * scale
    float scale;       ///< wire units per LSB (rpm, N, rad, V, degC)
    int32_t q_min;     ///< smallest valid raw - bias
    int32_t q_max;     ///< largest valid raw - bias
    float wire_per_si; ///< wire units per SI unit: 60 for rev/s -> rpm, else 1
    uint8_t start;     ///< first bit, Intel order (bit b is bit b % 8 of byte b / 8)
    uint8_t len;       ///< bits
    bool has_invalid;  ///< raw all-ones is Invalid (NaN)
} hf_can_signal_t;

/// The codec's table of scaled signals; *n gets its length (may be NULL).
const hf_can_signal_t *hf_can_signals(uint32_t *n);

#ifdef __cplusplus
}
#endif

#endif
