#include <iostream>

#include <fstream>

#include "quadtrack/mpi/mpi.hpp"
#include "src/cli/cli.hpp"

int main(int argc, char** argv) {
  quadtrack::mpi::init(&argc, &argv);
  if (quadtrack::mpi::isRoot()) return quadtrack::cli::runCli(argc, argv, std::cout, std::cerr);
  // Under mpirun every rank runs the command; rank 0 alone prints and writes
  // (the others compute their share and would print the same lines again).
  std::ofstream none;
  return quadtrack::cli::runCli(argc, argv, none, none);
}
