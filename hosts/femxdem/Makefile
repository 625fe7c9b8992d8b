# Makefile: the femxdem hosts (C and Fortran 2008) against the static libshearcell.
#
#   cargo build --release -p shearcell-ffi      # target/release/libshearcell.a
#   make -C hosts/femxdem                       # build/femxdem, build/femxdem_f
#   mpirun -np 2 hosts/femxdem/build/femxdem --help
#
# MPICC / MPIFC name the MPI compiler wrappers (OpenMPI's or MPICH's), LIB the static
# library, BUILD the output directory. -ffp-contract=off keeps both drivers' arithmetic
# free of fused multiply-adds, so that C and Fortran give the same bits on every target;
# -std=f2018 because include/shearcell.f90 has optional bind(c) arguments (TS 29113).
ROOT   ?= $(abspath ../..)
LIB    ?= $(ROOT)/target/release/libshearcell.a
BUILD  ?= build
MPICC  ?= mpicc
MPIFC  ?= mpif90
CFLAGS ?= -O2 -g -std=c99 -Wall -Wextra -pedantic -ffp-contract=off
FFLAGS ?= -O2 -g -std=f2018 -Wall -ffp-contract=off
LIBS    = $(LIB) -lm -lpthread -ldl

C_SOURCES = femxdem.c femxdem_options.c column.c rve_cells.c
C_HEADERS = column.h femxdem_options.h rve_cells.h
F_SOURCES = femxdem_column.f90 femxdem_cells.f90 femxdem_options.f90 femxdem_f.f90

all: $(BUILD)/femxdem $(BUILD)/femxdem_f

$(BUILD)/femxdem: $(C_SOURCES) $(C_HEADERS) $(ROOT)/include/shearcell.h $(LIB) | $(BUILD)
	$(MPICC) $(CFLAGS) -I$(ROOT)/include $(C_SOURCES) -o $@ $(LIBS)

$(BUILD)/shearcell.o: $(ROOT)/include/shearcell.f90 | $(BUILD)
	cd $(BUILD) && $(MPIFC) $(FFLAGS) -c $< -o shearcell.o

$(BUILD)/femxdem_f: $(BUILD)/shearcell.o $(F_SOURCES) $(LIB) | $(BUILD)
	cd $(BUILD) && $(MPIFC) $(FFLAGS) $(addprefix $(CURDIR)/,$(F_SOURCES)) shearcell.o -o femxdem_f $(LIBS)

$(BUILD):
	mkdir -p $@

clean:
	rm -rf $(BUILD)

.PHONY: all clean
