/* QEMU mps2-an386 (Cortex-M4F, ARM AN386): code in ZBT SSRAM1 at
 * 0x0000_0000 (4 MiB, the board's "flash"), data in ZBT SSRAM2/3 at
 * 0x2000_0000 (4 MiB). RAM is limited here to 256 KiB, a large MCU's
 * SRAM: the budget checked by scripts/mcu.sh is 48 KiB of it
 * (static RAM + stack). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM : ORIGIN = 0x20000000, LENGTH = 256K
}

/* The embedded recording gets its own output section, so that its size
 * is counted apart from the firmware's flash. */
SECTIONS
{
  .recording : ALIGN(4)
  {
    KEEP(*(.recording .recording.*));
  } > FLASH
} INSERT AFTER .rodata;
