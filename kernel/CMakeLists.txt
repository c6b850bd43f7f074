# filled in by the kernel
