// Verilator testbench: x = 1, y = 1, ui = vi = 0; one eval.
#include "Vtop.h"
#include <cstdio>
int main() {
  Vtop* t = new Vtop;
  t->x = 1; t->y = 1; t->ui = 0; t->vi = 0;
  t->eval();
  printf("o1=%d o2=%d\n", t->o1, t->o2);
  delete t;
  return 0;
}
