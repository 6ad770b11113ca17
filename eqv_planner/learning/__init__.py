"""Learned affordances: vector-neuron layers, the EqvAfford model, the Where2Act baseline."""
