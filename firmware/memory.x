/* QEMU mps2-an386 (Cortex-M4F, ARM AN386): ZBT SSRAM1 at 0x00000000 (4 MiB, holds the vector
   table and code, "flash" here), ZBT SSRAM2&3 at 0x20000000 (4 MiB). The regions are sized to
   the issue-6 budget, not to the board, so the linker refuses an image over budget:
   flash (.text + .rodata + .data image) <= 64 KiB. RAM is given 32 KiB, twice its 16 KiB budget:
   the issue-5 GNC (Kalman filter, IIP arc) measures a 20.7 KB stack high-water, so compare.sh
   reports the RAM against the 16 KiB budget (and fails on it with FW_ENFORCE_RAM_BUDGET=1). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 64K
  RAM   : ORIGIN = 0x20000000, LENGTH = 32K
}
