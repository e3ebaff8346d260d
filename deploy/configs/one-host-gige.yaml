# One host, eight real GigE Vision cameras (Aravis), everything on this machine.
#   hullcast calib convert ... --to studio --out /etc/hullcast/calibration.yaml
#   hullcast cameras                      # lists what Aravis finds: check serials
#   hullcast --log info studio --config /etc/hullcast/studio.yaml
# or run each daemon as a systemd unit (deploy/systemd/). Learn the background
# from the empty stage first: `hullcast capture --config ... --learn-background`.
room: gige-8
frame_rate: 25
calibration: /etc/hullcast/calibration.yaml
endpoints:
  capture_pub: tcp://127.0.0.1:7100
  assembler_push: tcp://127.0.0.1:7110
  sequencer_pull: tcp://127.0.0.1:7111
  mesh_pub: tcp://127.0.0.1:7120
  track_pub: tcp://127.0.0.1:7130
  health_pub: tcp://127.0.0.1:7140
  # Native clients and browsers on the studio network.
  client_pub: tcp://*:7200
  control: tcp://127.0.0.1:7300
  http: http://*:8080
security:
  # Replace with the output of `hullcast keys` (the viewer's record button
  # and every control request need it).
  control_token: change-me
hosts:
  - {name: studio, address: 127.0.0.1}
cameras:
  # Opened by serial; `address` is only a hint for Aravis' discovery.
  - {id: cam00, backend: aravis, host: studio, serial: "SERIAL-00", pixel_format: BayerRG8}
  - {id: cam01, backend: aravis, host: studio, serial: "SERIAL-01", pixel_format: BayerRG8}
  - {id: cam02, backend: aravis, host: studio, serial: "SERIAL-02", pixel_format: BayerRG8}
  - {id: cam03, backend: aravis, host: studio, serial: "SERIAL-03", pixel_format: BayerRG8}
  - {id: cam04, backend: aravis, host: studio, serial: "SERIAL-04", pixel_format: BayerRG8}
  - {id: cam05, backend: aravis, host: studio, serial: "SERIAL-05", pixel_format: BayerRG8}
  - {id: cam06, backend: aravis, host: studio, serial: "SERIAL-06", pixel_format: BayerRG8}
  - {id: cam07, backend: aravis, host: studio, serial: "SERIAL-07", pixel_format: BayerRG8}
capture:
  # A trigger box on the cameras' Line0 input; `software` triggers from this host.
  trigger: line0
  learn_frames: 30
  background_dir: /var/lib/hullcast/backgrounds
  background: {mode: statistical}
  camera: {exposure_us: 8000, gain_db: 0, packet_size: 8192}
recon:
  workers: 2
  min_cameras: 6
tracking: {}
server:
  recordings_dir: /var/lib/hullcast/recordings
