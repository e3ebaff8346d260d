# The embedded default room, as `hullcast studio --print-config` prints it: eight
# simulated GigE Vision cameras (Aravis fake cameras on 127.0.0.2–9, deploy/loopback-aliases)
# and every daemon on loopback. Copy it to start a config of your own.
# hullcast studio configuration: the embedded default room.
room: simulated-8
frame_rate: 25
calibration: ""          # empty: the simulator publishes its own calibration
endpoints:
  capture_pub: tcp://127.0.0.1:7100
  assembler_push: tcp://127.0.0.1:7110
  sequencer_pull: tcp://127.0.0.1:7111
  mesh_pub: tcp://127.0.0.1:7120
  track_pub: tcp://127.0.0.1:7130
  health_pub: tcp://127.0.0.1:7140
  client_pub: tcp://127.0.0.1:7200
  control: tcp://127.0.0.1:7300
  capture_control: tcp://127.0.0.1:7310
  http: http://127.0.0.1:8080
security:
  control_token: hullcast-local
hosts:
  - {name: local, address: 127.0.0.1}
cameras:
  - {id: cam00, backend: aravis, host: local, address: 127.0.0.2, serial: HC-SIM-00}
  - {id: cam01, backend: aravis, host: local, address: 127.0.0.3, serial: HC-SIM-01}
  - {id: cam02, backend: aravis, host: local, address: 127.0.0.4, serial: HC-SIM-02}
  - {id: cam03, backend: aravis, host: local, address: 127.0.0.5, serial: HC-SIM-03}
  - {id: cam04, backend: aravis, host: local, address: 127.0.0.6, serial: HC-SIM-04}
  - {id: cam05, backend: aravis, host: local, address: 127.0.0.7, serial: HC-SIM-05}
  - {id: cam06, backend: aravis, host: local, address: 127.0.0.8, serial: HC-SIM-06}
  - {id: cam07, backend: aravis, host: local, address: 127.0.0.9, serial: HC-SIM-07}
sim:
  motion: handshake
  seed: 1
  num_cameras: 8
  layout: ring
  # 320x240: on a 2-core host the eight simulated cameras, their renderer and
  # the room share the cores; at 640x480 the cameras delivered about 10 of
  # 25 fps and every mesh frame lacked views (4x the pixels to render and to
  # subtract). Real or bigger rooms set their own size.
  width: 320
  height: 240
  frame_rate: 25
  # The first 50 frames show the empty stage, as a real room records before the
  # performers walk in: the capture daemon learns its background from them.
  empty_frames: 50
capture:
  learn_frames: 20
  # Frame ids are wall-clock slots: a restarted capture daemon continues the
  # room's sequence (ids from its own start would begin again at 0, and the
  # recon sequencer would drop them as late).
  frame_id_origin: wall
  # The simulated cameras stamp exposures on this host's clock, as PTP cameras
  # in the room's time base do: frame ids come from the exposure stamps
  # (the default for a room with a sim: section).
  camera_clock: room
  # Green screen with shadows: chroma key and the statistical model together.
  background: {mode: combined}
recon: {}
tracking: {}
server: {}
