#!/usr/bin/env node
// An independent MAVLink gimbal device over UDP for qservo's peer test
// (tests/drivers/mavlink_peer_test.cpp): every frame is split, checked (CRC with node-mavlink's
// own CRC_EXTRA table), decoded and encoded by node-mavlink, none by qservo's codec.
//
//   node gimbal_peer.js [--host 127.0.0.1] [--port 0] [--sysid 1] [--compid 154] [--log FILE]
//                       [--limits-deg RMIN,RMAX,PMIN,PMAX,YMIN,YMAX] [--hold-euler-deg R,P,Y]
//                       [--failure-flags N] [--failure-after-s S] [--silent-after-s S]
//
// It prints "gimbal_peer: listening on udp:HOST:PORT" on stdout once bound (port 0: any free
// port), answers the first sender it hears (the manager) and behaves as a Gimbal Protocol v2
// device:
//  - HEARTBEAT once a second (MAV_TYPE_GIMBAL, MAV_AUTOPILOT_INVALID) once a manager is known;
//  - COMMAND_LONG MAV_CMD_REQUEST_MESSAGE (512): GIMBAL_DEVICE_INFORMATION (vendor "node-mavlink
//    peer", the limits given in MAVLink's angles, roll/pitch/yaw axes and locks) or one
//    GIMBAL_DEVICE_ATTITUDE_STATUS, each after a COMMAND_ACK accepted; MAV_CMD_SET_MESSAGE_INTERVAL
//    (511) for GIMBAL_DEVICE_ATTITUDE_STATUS starts the status stream at that interval (µs);
//    other commands are acknowledged UNSUPPORTED;
//  - the status reports the last GIMBAL_DEVICE_SET_ATTITUDE's q and angular velocity (a gimbal
//    that follows at once), or with --hold-euler-deg a fixed attitude (MAVLink's roll, pitch,
//    yaw in degrees, FRD: pitch positive up, yaw positive right), and --failure-flags from
//    --failure-after-s seconds after the first setpoint (0: at once);
//  - --silent-after-s: nothing more is sent from that many seconds after the first setpoint.
// Every message received is written to --log (default stdout) as one JSON object a line:
// {"msg": NAME, "msgid", "sysid", "compid", "seq", "magic", "len", "fields": {...}} with the
// fields under their names in the XML (target_system, param1, ...), and for
// GIMBAL_DEVICE_SET_ATTITUDE "euler_deg" {roll, pitch, yaw} computed here from q. A frame whose
// CRC fails is logged as {"event": "crc_error", ...}; one node-mavlink does not know as
// {"event": "unknown", ...}.
'use strict';

const dgram = require('node:dgram');
const fs = require('node:fs');
const { PassThrough } = require('node:stream');
const {
  MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, minimal, common,
} = require('node-mavlink');

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const MAV_CMD_SET_MESSAGE_INTERVAL = 511;
const MAV_CMD_REQUEST_MESSAGE = 512;
const MAV_RESULT_ACCEPTED = 0;
const MAV_RESULT_DENIED = 2;
const MAV_RESULT_UNSUPPORTED = 3;
const MSG_INFORMATION = 283;
const MSG_STATUS = 285;
const MAV_TYPE_GIMBAL = 26;
const MAV_AUTOPILOT_INVALID = 8;
const MAV_STATE_STANDBY = 3;
const MAV_STATE_ACTIVE = 4;
// GIMBAL_DEVICE_CAP_FLAGS: HAS_ROLL_AXIS 4, HAS_ROLL_LOCK 16, HAS_PITCH_AXIS 32,
// HAS_PITCH_LOCK 128, HAS_YAW_AXIS 256, HAS_YAW_LOCK 1024.
const CAPS = 4 | 16 | 32 | 128 | 256 | 1024;
// GIMBAL_DEVICE_FLAGS of the status: ROLL_LOCK 4, PITCH_LOCK 8, YAW_IN_VEHICLE_FRAME 32.
const STATUS_FLAGS = 4 | 8 | 32;
const RAD = Math.PI / 180;

function options(argv) {
  const o = {
    host: '127.0.0.1', port: 0, sysid: 1, compid: 154, log: '',
    limits: [-45, 45, -90, 45, -170, 170], hold: null,
    failureFlags: 0, failureAfter: 0, silentAfter: -1,
  };
  const numbers = (s, n, what) => {
    const v = s.split(',').map(Number);
    if (v.length !== n || v.some((x) => !Number.isFinite(x))) throw new Error(`${what}: expected ${n} numbers`);
    return v;
  };
  for (let i = 2; i < argv.length; i += 2) {
    const key = argv[i];
    const value = argv[i + 1];
    if (value === undefined) throw new Error(`${key} needs a value`);
    switch (key) {
      case '--host': o.host = value; break;
      case '--port': o.port = Number(value); break;
      case '--sysid': o.sysid = Number(value); break;
      case '--compid': o.compid = Number(value); break;
      case '--log': o.log = value; break;
      case '--limits-deg': o.limits = numbers(value, 6, key); break;
      case '--hold-euler-deg': o.hold = numbers(value, 3, key); break;
      case '--failure-flags': o.failureFlags = Number(value); break;
      case '--failure-after-s': o.failureAfter = Number(value); break;
      case '--silent-after-s': o.silentAfter = Number(value); break;
      default: throw new Error(`unknown option ${key}`);
    }
  }
  return o;
}

// MAVLink's Tait-Bryan angles (yaw, then pitch, then roll, intrinsic) of a unit quaternion
// [w, x, y, z] and back [rad].
function eulerOf(q) {
  const [w, x, y, z] = q;
  const roll = Math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  const pitch = Math.asin(Math.max(-1, Math.min(1, 2 * (w * y - z * x))));
  const yaw = Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  return { roll, pitch, yaw };
}
function quatOf(roll, pitch, yaw) {
  const cr = Math.cos(roll / 2); const sr = Math.sin(roll / 2);
  const cp = Math.cos(pitch / 2); const sp = Math.sin(pitch / 2);
  const cy = Math.cos(yaw / 2); const sy = Math.sin(yaw / 2);
  return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
    cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy];
}

// JSON with BigInt (uint64 fields) as numbers and NaN as null.
function json(v) {
  return JSON.stringify(v, (_, x) => (typeof x === 'bigint' ? Number(x) : x));
}

function main() {
  const o = options(process.argv);
  const out = o.log ? fs.openSync(o.log, 'a') : 1;
  const log = (obj) => fs.writeSync(out, `${json(obj)}\n`);
  const protocol = new MavLinkProtocolV2(o.sysid, o.compid);
  const socket = dgram.createSocket('udp4');
  const started = Date.now();
  let seq = 0;
  let manager = null; // {address, port, sysid, compid}
  let firstSetpoint = null; // ms
  let q = [1, 0, 0, 0];
  let w = [0, 0, 0];
  if (o.hold) q = quatOf(o.hold[0] * RAD, o.hold[1] * RAD, o.hold[2] * RAD);
  let statusTimer = null;
  let setpoints = 0;

  const since = (t) => (t === null ? -1 : (Date.now() - t) / 1000);
  const silent = () => o.silentAfter >= 0 && firstSetpoint !== null && since(firstSetpoint) >= o.silentAfter;
  const send = (msg) => {
    if (!manager || silent()) return;
    const buffer = protocol.serialize(msg, seq);
    seq = (seq + 1) & 255;
    socket.send(buffer, manager.port, manager.address);
  };

  const ack = (command, result) => {
    const a = new common.CommandAck();
    a.command = command;
    a.result = result;
    a.progress = 0;
    a.resultParam2 = 0;
    a.targetSystem = manager.sysid;
    a.targetComponent = manager.compid;
    send(a);
  };
  const information = () => {
    const m = new common.GimbalDeviceInformation();
    m.timeBootMs = Date.now() - started;
    m.vendorName = 'node-mavlink peer';
    m.modelName = 'qservo test gimbal';
    m.customName = '';
    m.firmwareVersion = (3 << 16) | (2 << 8) | 1; // 1.2.3
    m.hardwareVersion = 1;
    m.uid = 0x1234n;
    m.capFlags = CAPS;
    m.customCapFlags = 0;
    [m.rollMin, m.rollMax, m.pitchMin, m.pitchMax, m.yawMin, m.yawMax] = o.limits.map((d) => d * RAD);
    m.gimbalDeviceId = 0;
    send(m);
  };
  const status = () => {
    const m = new common.GimbalDeviceAttitudeStatus();
    m.targetSystem = manager.sysid;
    m.targetComponent = manager.compid;
    m.timeBootMs = Date.now() - started;
    m.flags = STATUS_FLAGS;
    m.q = q.slice();
    [m.angularVelocityX, m.angularVelocityY, m.angularVelocityZ] = o.hold ? [0, 0, 0] : w;
    const failing = o.failureFlags && firstSetpoint !== null && since(firstSetpoint) >= o.failureAfter;
    m.failureFlags = failing ? o.failureFlags : 0;
    m.deltaYaw = NaN;
    m.deltaYawVelocity = NaN;
    m.gimbalDeviceId = 0;
    send(m);
  };
  const stream = (intervalUs) => {
    if (statusTimer) clearInterval(statusTimer);
    statusTimer = null;
    if (intervalUs > 0) statusTimer = setInterval(status, Math.max(1, Math.round(intervalUs / 1000)));
  };

  const onPacket = (packet) => {
    const h = packet.header;
    const clazz = REGISTRY[h.msgid];
    if (!clazz) {
      log({ event: 'unknown', msgid: h.msgid, sysid: h.sysid, compid: h.compid });
      return;
    }
    const data = packet.protocol.data(packet.payload, clazz);
    const fields = {};
    for (const f of clazz.FIELDS) fields[f.source] = data[f.name];
    const line = {
      msg: clazz.MSG_NAME, msgid: h.msgid, sysid: h.sysid, compid: h.compid, seq: h.seq,
      magic: h.magic, len: h.payloadLength, fields,
    };
    if (h.msgid === common.GimbalDeviceSetAttitude.MSG_ID) {
      const e = eulerOf(data.q);
      line.euler_deg = { roll: e.roll / RAD, pitch: e.pitch / RAD, yaw: e.yaw / RAD };
    }
    log(line);

    if (h.msgid === minimal.Heartbeat.MSG_ID) {
      manager.sysid = h.sysid;
      manager.compid = h.compid;
    } else if (h.msgid === common.CommandLong.MSG_ID) {
      const forUs = (data.targetSystem === o.sysid || data.targetSystem === 0) &&
        (data.targetComponent === o.compid || data.targetComponent === 0);
      if (!forUs) return;
      const wanted = Math.round(data._param1);
      if (data.command === MAV_CMD_REQUEST_MESSAGE && wanted === MSG_INFORMATION) {
        ack(data.command, MAV_RESULT_ACCEPTED);
        information();
      } else if (data.command === MAV_CMD_REQUEST_MESSAGE && wanted === MSG_STATUS) {
        ack(data.command, MAV_RESULT_ACCEPTED);
        status();
      } else if (data.command === MAV_CMD_SET_MESSAGE_INTERVAL && wanted === MSG_STATUS) {
        const us = data._param2;
        if (!Number.isFinite(us) || us < -1) {
          ack(data.command, MAV_RESULT_DENIED);
          return;
        }
        ack(data.command, MAV_RESULT_ACCEPTED);
        stream(us === 0 ? 200000 : us);
      } else {
        ack(data.command, MAV_RESULT_UNSUPPORTED);
      }
    } else if (h.msgid === common.GimbalDeviceSetAttitude.MSG_ID) {
      if (firstSetpoint === null) firstSetpoint = Date.now();
      ++setpoints;
      if (!o.hold && data.q.every(Number.isFinite)) {
        q = data.q.slice();
        w = [data.angularVelocityX, data.angularVelocityY, data.angularVelocityZ].map((x) => (Number.isFinite(x) ? x : 0));
      }
    }
  };

  const input = new PassThrough();
  const splitter = new MavLinkPacketSplitter({}, {
    onCrcError: (buffer) => log({ event: 'crc_error', msgid: buffer.length >= 10 ? buffer.readUIntLE(7, 3) : -1, bytes: buffer.length }),
  });
  input.pipe(splitter).pipe(new MavLinkPacketParser()).on('data', onPacket);

  socket.on('message', (buffer, rinfo) => {
    if (!manager) manager = { address: rinfo.address, port: rinfo.port, sysid: 0, compid: 0 };
    manager.address = rinfo.address;
    manager.port = rinfo.port;
    input.write(buffer);
  });
  socket.on('error', (e) => {
    process.stderr.write(`gimbal_peer: ${e.message}\n`);
    process.exit(1);
  });
  setInterval(() => {
    const hb = new minimal.Heartbeat();
    hb.type = MAV_TYPE_GIMBAL;
    hb.autopilot = MAV_AUTOPILOT_INVALID;
    hb.baseMode = 0;
    hb.customMode = 0;
    hb.systemStatus = setpoints > 0 ? MAV_STATE_ACTIVE : MAV_STATE_STANDBY;
    hb.mavlinkVersion = 3;
    send(hb);
  }, 1000);
  const stop = () => process.exit(0);
  process.on('SIGTERM', stop);
  process.on('SIGINT', stop);
  socket.bind(o.port, o.host, () => {
    const a = socket.address();
    process.stdout.write(`gimbal_peer: listening on udp:${a.address}:${a.port}\n`);
  });
}

try {
  main();
} catch (e) {
  process.stderr.write(`gimbal_peer: ${e.message}\n`);
  process.exit(2);
}
