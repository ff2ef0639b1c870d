"""capermoma_bt.experiments"""
