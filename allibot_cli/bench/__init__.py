"""`allibot bench`: choose the optimiser's settings in simulation, as the paper did."""
