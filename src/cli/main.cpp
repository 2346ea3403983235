#include <iostream>

#include "src/cli/cli.hpp"

int main(int argc, char** argv) {
  return quadtrack::cli::runCli(argc, argv, std::cout, std::cerr);
}
