# The scheduler: runs the components' tasks in a fixed order every minor frame, against budgets.
strapdown_library(cyclic_executive)
