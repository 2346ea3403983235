#pragma once
// Planted: NLopt must stay out of tune's public headers.
#include <nlopt.hpp>
