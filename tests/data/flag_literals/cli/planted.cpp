// Planted for layers_planted_flag_literals_are_caught (cmake/check_flag_literals.py):
// four literal spellings of described flags, then the allowed forms.
struct PlantedParams {
  template <typename Archive>
  static void Describe(Archive& a) {
    a(field("frame_rate", &PlantedParams::frame_rate_hz).flag("--planted-rate"));
    a(field("seed", &PlantedParams::seed).flag("--planted-seed"));
  }
};

void plantedOptions(CLI::App* cmd, PlantedParams* p, const CLI::App& given) {
  // Found: a registration, an alias list, an error and a count.
  cmd->add_option("--planted-rate", p->frame_rate_hz, "Frames per second");
  cmd->add_option("--planted-seed,--old-seed", p->seed, "Seed");
  if (p->frame_rate_hz <= 0) throw ParamError("--planted-rate", "a rate > 0", "0");
  if (given.count("--planted-seed") > 0) return;
  // Allowed: the description's own flag, an example command line, a flag no
  // description gives.
  cmd->add_option(flagName(&PlantedParams::frame_rate_hz), p->frame_rate_hz, "Frames per second");
  const std::vector<std::string> example = {"--planted-rate", "30"};
  cmd->add_option("--planted-other", p->seed, "Not a described field");
}
