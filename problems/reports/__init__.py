"""Reports above the problems: the paper reproduction and the performance bench."""
