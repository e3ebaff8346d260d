// hullcast keys: fresh secrets for a studio spread over several hosts — a
// CURVE key pair for the binding (server) side, one for the connecting
// (client) side and a control token — printed as the `security:` section of
// a studio config (DESIGN.md §2; deploy/configs/multi-host.yaml). Every host
// of the room gets the same section; keep the file readable by the hullcast
// user only.
#include <fstream>
#include <iostream>
#include <string>

#include "app/command.h"
#include "core/transport.h"

namespace hullcast::app {
namespace {

// 24 bytes from the kernel's CSPRNG as hex: a token nobody guesses.
Result<std::string> RandomToken() {
  std::ifstream urandom("/dev/urandom", std::ios::binary);
  unsigned char bytes[24];
  if (!urandom.read(reinterpret_cast<char*>(bytes), sizeof(bytes))) {
    return UnavailableError("cannot read /dev/urandom");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string token;
  for (unsigned char b : bytes) {
    token += kHex[b >> 4];
    token += kHex[b & 15];
  }
  return token;
}

int Run() {
  auto server = transport::GenerateCurveKeyPair();
  auto client = transport::GenerateCurveKeyPair();
  auto token = RandomToken();
  for (const Status& s : {server.status(), client.status(), token.status()}) {
    if (!s.ok()) {
      std::cerr << "hullcast keys: " << s.ToString() << "\n";
      return 1;
    }
  }
  // Z85 uses YAML's special characters (#, :, {, ...) but never a single
  // quote, so single-quoted scalars hold every key as is.
  std::cout << "security:\n"
            << "  server_public_key: '" << server->public_key << "'\n"
            << "  server_secret_key: '" << server->secret_key << "'\n"
            << "  client_public_key: '" << client->public_key << "'\n"
            << "  client_secret_key: '" << client->secret_key << "'\n"
            << "  control_token: '" << *token << "'\n";
  return 0;
}

RegisterCommand reg("keys", [](CLI::App& root, CommandContext& ctx) {
  auto* sub = root.add_subcommand("keys", "print fresh CURVE keys and a control token as a config's security: section");
  sub->callback([&ctx] { ctx.exit_code = Run(); });
});

}  // namespace
}  // namespace hullcast::app
