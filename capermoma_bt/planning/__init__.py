"""capermoma_bt.planning"""
