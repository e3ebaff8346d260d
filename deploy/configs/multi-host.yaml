# A room spread over five hosts on the studio network 10.0.0.0/24:
#
#   capture-a 10.0.0.11  cam00–cam03   hullcast capture --host capture-a
#   capture-b 10.0.0.12  cam04–cam07   hullcast capture --host capture-b
#   recon-1   10.0.0.20  assembler, sequencer, 2 workers
#                                      hullcast recon --role assembler | sequencer | worker
#   recon-2   10.0.0.21  2 more workers hullcast recon --role worker
#   server    10.0.0.30  tracking, gateway, viewer, control
#                                      hullcast track; hullcast serve
#
# Every host gets this same file (e.g. /etc/hullcast/studio.yaml) and the same
# calibration. Binding sides: each capture host binds its own capture_pub and
# health_pub (hosts[].endpoints); the assembler connects to the list of all
# capture PUBs, the gateway to all health PUBs; recon-1 binds the assembler's
# ROUTER (workers connect DEALERs, least-loaded dispatch), the sequencer's PULL and the mesh PUB; the server binds track, client,
# control, the capture-control PUB (learn background) and HTTP. Cameras are triggered by one trigger box wired to every
# camera's Line0, and frame ids come from wall time (PTP/NTP on every host),
# so both capture hosts give a trigger the same id.
#
# Security: every ZeroMQ link between hosts is CURVE-encrypted with the keys
# below (binding sockets are servers, connecting sockets clients), and the
# control API needs the token. THESE ARE EXAMPLE KEYS: make your own with
# `hullcast keys`, paste its output over the security: section, and keep the
# file readable by the hullcast user only.
room: multi-host-8
frame_rate: 25
calibration: /etc/hullcast/calibration.yaml
endpoints:
  capture_pub: tcp://10.0.0.11:7100,tcp://10.0.0.12:7100
  health_pub: tcp://10.0.0.11:7140,tcp://10.0.0.12:7140
  assembler_push: tcp://10.0.0.20:7110
  sequencer_pull: tcp://10.0.0.20:7111
  mesh_pub: tcp://10.0.0.20:7120
  track_pub: tcp://10.0.0.30:7130
  client_pub: tcp://10.0.0.30:7200
  control: tcp://10.0.0.30:7300
  capture_control: tcp://10.0.0.30:7310
  http: http://10.0.0.30:8080
security:
  server_public_key: 'lqhhzJ$5$vG}.q}J{r[TTf4&s&VZU!OG}F[U(w8W'
  server_secret_key: '8AK{V7{?tlWJRnem)d/RZW9+zP*+T0W<)zhtv66D'
  client_public_key: '(9AK#UXl?Cw39G!@zw3X!e6h8i@7W.NE78&{LM$6'
  client_secret_key: 'ep!VM9yrIIuPnMk<nxgbx^WQe&IkgCEq[xh2(i9N'
  control_token: '982284923593ba67b19df54f226d187ad5686c8314c26b08'
hosts:
  - name: capture-a
    address: 10.0.0.11
    endpoints: {capture_pub: "tcp://10.0.0.11:7100", health_pub: "tcp://10.0.0.11:7140"}
  - name: capture-b
    address: 10.0.0.12
    endpoints: {capture_pub: "tcp://10.0.0.12:7100", health_pub: "tcp://10.0.0.12:7140"}
  - {name: recon-1, address: 10.0.0.20}
  - {name: recon-2, address: 10.0.0.21}
  - {name: server, address: 10.0.0.30}
cameras:
  - {id: cam00, backend: aravis, host: capture-a, serial: "SERIAL-00", pixel_format: BayerRG8}
  - {id: cam01, backend: aravis, host: capture-a, serial: "SERIAL-01", pixel_format: BayerRG8}
  - {id: cam02, backend: aravis, host: capture-a, serial: "SERIAL-02", pixel_format: BayerRG8}
  - {id: cam03, backend: aravis, host: capture-a, serial: "SERIAL-03", pixel_format: BayerRG8}
  - {id: cam04, backend: aravis, host: capture-b, serial: "SERIAL-04", pixel_format: BayerRG8}
  - {id: cam05, backend: aravis, host: capture-b, serial: "SERIAL-05", pixel_format: BayerRG8}
  - {id: cam06, backend: aravis, host: capture-b, serial: "SERIAL-06", pixel_format: BayerRG8}
  - {id: cam07, backend: aravis, host: capture-b, serial: "SERIAL-07", pixel_format: BayerRG8}
capture:
  trigger: line0
  frame_id_origin: wall
  learn_frames: 30
  background_dir: /var/lib/hullcast/backgrounds
  background: {mode: statistical}
  camera: {exposure_us: 8000, gain_db: 0, packet_size: 8192, enable_ptp: true}
recon:
  workers: 2
  min_cameras: 6
tracking: {}
server:
  recordings_dir: /var/lib/hullcast/recordings
